"""The seed as a notebook (nbclient): the display output is the offline viewer, no pythreejs.

Then the executed notebook, exported to HTML with nbconvert and opened in
Chromium with the network cut off, still shows both animations.
"""

from __future__ import annotations

import base64
import json
import re
import sys

import numpy as np
import pytest
from helpers import require, viewer_data
from seed_code import seed_cells

#: After the seed's cells: the same scene, live (sliders that re-simulate in the page).
LIVE = "scene.display_jupyter(axes_arrow_length=1.0, live=True)"


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """The seed notebook, executed in a kernel running this Python."""
    nbformat = require("nbformat")
    from nbclient import NotebookClient

    work = tmp_path_factory.mktemp("notebook")
    spec = work / "jupyter" / "kernels" / "multibody-test"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "multibody test", "language": "python"}))
    mp = pytest.MonkeyPatch()
    mp.setenv("JUPYTER_PATH", str(work / "jupyter"))
    mp.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_markdown_cell("# Multi Degree of Freedom Holonomic System")]
    notebook.cells += [nbformat.v4.new_code_cell(cell) for cell in seed_cells()]
    notebook.cells.append(nbformat.v4.new_code_cell(LIVE))
    try:
        NotebookClient(notebook, timeout=300, kernel_name="multibody-test",
                       resources={"metadata": {"path": str(work)}}).execute()
    finally:
        mp.undo()
    path = work / "seed.ipynb"
    nbformat.write(notebook, path)
    return notebook, path


def _viewer_outputs(cell) -> list[str]:
    return [o["data"]["text/html"] for o in cell.outputs
            if o.get("output_type") == "display_data" and "text/html" in o.get("data", {})]


def test_notebook_shows_the_offline_viewer(executed):
    notebook, _ = executed
    errors = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs
              if o.get("output_type") == "error"]
    assert errors == []
    displays = [c for c in notebook.cells if "display_jupyter" in c.source]
    assert len(displays) == 3 and displays[-1].source == LIVE
    first, second, live = (_viewer_outputs(c) for c in displays)
    assert len(first) == len(second) == len(live) == 1
    assert viewer_data(live[0])["live"]["available"] is True
    for shown in first + second + live:
        assert shown.startswith('<div class="multibody-viewer">') and "<iframe" in shown
        assert 'sandbox="allow-scripts"' in shown
        assert "pythreejs" not in shown and "jupyter-widgets" not in shown
        assert not re.search(r"""(src|href)=&quot;https?:""", shown)
    everything = json.dumps([c.outputs for c in notebook.cells if c.cell_type == "code"])
    assert "application/vnd.jupyter.widget-view+json" not in everything
    before, after = viewer_data(first[0]), viewer_data(second[0])
    def block_x(data):                      # q1, the block's x, at t = 0
        return np.frombuffer(base64.b64decode(data["states"]), "<f8")[0]

    assert block_x(before) == pytest.approx(1.0) and block_x(after) == pytest.approx(5.0)


def test_nbconvert_export_shows_the_viewer_offline(executed, browser, tmp_path):
    require("nbconvert")
    from nbconvert import HTMLExporter

    notebook, _ = executed
    body, _ = HTMLExporter().from_notebook_node(notebook)
    path = tmp_path / "seed.html"
    path.write_text(body, encoding="utf-8")
    page = browser.new_page(viewport={"width": 1100, "height": 900})
    page.route("**/*", lambda route: route.continue_()
               if route.request.url.startswith(("file:", "data:", "blob:", "about:"))
               else route.abort())
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    try:
        page.goto(path.as_uri())
        frames = [f.content_frame() for f in page.query_selector_all("div.multibody-viewer iframe")]
        assert len(frames) == 3
        for frame, q1 in zip(frames, [1.0, 5.0, 5.0]):
            frame.wait_for_function("window.multibodyViewer !== undefined", timeout=20000)
            frame.evaluate("multibodyViewer.pause(); multibodyViewer.setTime(0)")
            assert frame.evaluate("multibodyViewer.matrix('block')")[12] == pytest.approx(q1)
            assert frame.evaluate("document.getElementById('mb-error').style.display") != "block"
        # the live one re-simulates, offline, in the exported page
        result = frames[2].evaluate("multibodyViewer.setParameter('q1', 2.5)")
        assert result["source"] == "browser"
        block = frames[2].evaluate("multibodyViewer.setTime(0), multibodyViewer.matrix('block')")
        assert block[12] == pytest.approx(2.5)
        assert not [e for e in errors if "multibody" in e or "three" in e.lower()]
        assert page.query_selector(".multibody-untrusted") is None   # its script ran
    finally:
        page.close()
