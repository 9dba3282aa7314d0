"""display_jupyter in the real front ends: JupyterLab 4 and Notebook 7, driven in Chromium.

A local Jupyter server (127.0.0.1, no token) serves a one-cell notebook; the
test runs the cell in each front end and checks that the output is the
viewer, animated where Python says. The server, kernel and settings live in
a temporary directory.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest
from helpers import require

require("jupyterlab")
require("notebook")

CELL = """\
from multibody.models.multidof_holonomic import derive, multidof_holonomic
from multibody.viz.seed_scene import scene
model = derive(); sys = multidof_holonomic(model); s = scene(model, sys)
s.display_jupyter(axes_arrow_length=1.0)"""
LIVE_CELL = CELL.replace("s.display_jupyter(axes_arrow_length=1.0)",
                         "s.display_jupyter(axes_arrow_length=1.0, live=True)")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    import nbformat

    root = tmp_path_factory.mktemp("jupyter")
    home = root / ".jupyter-home"
    spec = home / "data" / "kernels" / "multibody-test"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "multibody test", "language": "python"}))
    notebook = nbformat.v4.new_notebook()
    notebook.metadata["kernelspec"] = {"name": "multibody-test", "display_name": "multibody test",
                                       "language": "python"}
    notebook.cells = [nbformat.v4.new_code_cell(LIVE_CELL)]
    nbformat.write(notebook, root / "live.ipynb")
    notebook.cells = [nbformat.v4.new_code_cell(CELL)]
    nbformat.write(notebook, root / "viewer.ipynb")
    # as if run elsewhere: an output the front end does not trust
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    shown = scene(model, multidof_holonomic(model)).to_iframe(axes_arrow_length=1.0)
    notebook.cells[0].outputs = [nbformat.v4.new_output(
        "display_data", data={"text/html": shown, "text/plain": "<IPython.core.display.HTML>"})]
    notebook.cells[0].execution_count = 1
    nbformat.write(notebook, root / "untrusted.ipynb")
    port = _free_port()
    env = {**__import__("os").environ,
           "JUPYTER_PATH": str(home / "data"), "JUPYTER_CONFIG_DIR": str(home / "config"),
           "JUPYTER_RUNTIME_DIR": str(home / "runtime"),
           "JUPYTERLAB_SETTINGS_DIR": str(home / "settings"),
           "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces")}
    process = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
         "--ServerApp.token=", "--ServerApp.password=", f"--ServerApp.root_dir={root}",
         "--allow-root", "--ServerApp.open_browser=False"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            urllib.request.urlopen(f"{url}/api/status", timeout=2)
            break
        except OSError:
            if time.monotonic() > deadline or process.poll() is not None:
                process.terminate()
                pytest.fail("the Jupyter server did not start")
            time.sleep(0.3)
    yield url
    process.terminate()
    try:
        process.wait(timeout=15)
    except subprocess.TimeoutExpired:
        process.kill()


@pytest.mark.parametrize("front_end", ["lab/tree", "notebooks"], ids=["JupyterLab", "Notebook7"])
def test_display_jupyter_in_front_end(browser, server, seed, front_end):
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    try:
        page.goto(f"{server}/{front_end}/viewer.ipynb")
        page.wait_for_selector(".jp-Notebook .jp-Cell .jp-InputArea-editor", timeout=60000)
        page.wait_for_timeout(1000)
        if page.query_selector(".jp-Dialog"):                      # e.g. a kernel chooser
            page.click(".jp-Dialog .jp-mod-accept")
        page.click(".jp-Cell .jp-InputArea-editor")
        page.keyboard.press("Shift+Enter")
        iframe = page.wait_for_selector("div.multibody-viewer iframe", timeout=120000)
        frame = iframe.content_frame()
        frame.wait_for_function("window.multibodyViewer !== undefined", timeout=30000)
        times = seed.scene.trajectory()[0]
        frame.evaluate(f"multibodyViewer.pause(); multibodyViewer.setTime({times[60]})")
        for name, expected in seed.scene.matrices().items():
            got = frame.evaluate(f"multibodyViewer.matrix('{name}')")
            np.testing.assert_allclose(got, expected[60].T.ravel(), atol=1e-9)
        assert frame.evaluate("document.getElementById('mb-error').textContent") == ""
        assert iframe.bounding_box()["height"] > 400
        assert page.query_selector(".multibody-untrusted") is None    # the script removed it
    finally:
        page.close()


def test_live_page_in_jupyterlab(browser, server):
    """display_jupyter(live=True): a slider change re-simulates inside the notebook output."""
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz import apply_values
    from multibody.viz.seed_scene import scene

    page = browser.new_page(viewport={"width": 1200, "height": 900})
    try:
        page.goto(f"{server}/lab/workspaces/live-test/tree/live.ipynb")   # its own workspace
        page.wait_for_selector(".jp-Notebook .jp-Cell .jp-InputArea-editor", timeout=60000)
        page.wait_for_timeout(1000)
        if page.query_selector(".jp-Dialog"):
            page.click(".jp-Dialog .jp-mod-accept")
        page.click(".jp-Cell .jp-InputArea-editor")
        page.keyboard.press("Shift+Enter")
        iframe = page.wait_for_selector("div.multibody-viewer iframe", timeout=120000)
        frame = iframe.content_frame()
        frame.wait_for_function("window.multibodyViewer !== undefined", timeout=30000)
        frame.eval_on_selector("input[aria-label='k']",
                               "s => { s.value = 90; s.dispatchEvent(new Event('input')); }")
        frame.wait_for_function("() => multibodyViewer.source() === 'browser'", timeout=30000)
        got = frame.evaluate("multibodyViewer.pause(), multibodyViewer.setTime(2.0), "
                             "multibodyViewer.matrix('bob')")
        model = derive()
        system = multidof_holonomic(model)
        apply_values(system, {"k": 90.0})
        system.times = np.linspace(0.0, 2.0, 3)
        expected = scene(model, system).matrices()["bob"][-1]
        np.testing.assert_allclose(got[12:15], expected[:3, 3], atol=1e-4)
        assert frame.evaluate("multibodyViewer.lastSimulationMs") > 0
    finally:
        page.close()


@pytest.mark.parametrize("front_end", ["lab/tree", "notebooks"], ids=["JupyterLab", "Notebook7"])
def test_untrusted_output_says_why_it_is_hidden(browser, server, front_end):
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    try:
        page.goto(f"{server}/{front_end}/untrusted.ipynb")
        note = page.wait_for_selector(".jp-OutputArea .multibody-untrusted", timeout=60000)
        assert "not trusted" in note.inner_text() and note.is_visible()
        assert page.query_selector(".jp-OutputArea iframe") is None    # sanitised away
    finally:
        page.close()
