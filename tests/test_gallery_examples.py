"""Every gallery example (``examples/plot_*.py``) runs, draws its figures and writes its pages.

sphinx-gallery executes these scripts when the docs are built; this runs each
the same way (as ``__main__``, in a folder of its own, with matplotlib's Agg
backend) so that ``make test`` proves they run. Each must also have the header
sphinx-gallery needs (a module docstring opening with a title underlined with
``=``), leave at least one figure, and write every 3D page it embeds (the
``save_html('NAME.html')`` beside an ``IFrame('NAME.html', ...)``).
The examples that take longest are marked ``slow`` (``-m "not slow"`` skips them).
"""

import ast
import re
import runpy
from pathlib import Path

import matplotlib
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
PAGES = sorted(EXAMPLES.glob("plot_*.py"))
#: The slowest: 4 to 15 s each here (a 2-core machine under load, the compile cache warm).
SLOW = {"plot_bicycle_eigenvalues.py", "plot_sweep_dask.py", "plot_swing_up.py",
        "plot_n_link_pendulum.py"}


def _header(source: str) -> list[str]:
    docstring = ast.get_docstring(ast.parse(source), clean=True) or ""
    return [line for line in docstring.splitlines() if line.strip()][:2]


def test_the_gallery_has_its_examples_and_header():
    assert len(PAGES) >= 12
    assert (EXAMPLES / "GALLERY_HEADER.rst").read_text().splitlines()[2:4] == ["Gallery",
                                                                               "======="]


@pytest.mark.parametrize("path", [pytest.param(p, id=p.stem,
                                               marks=[pytest.mark.slow] if p.name in SLOW
                                               else [])
                                  for p in PAGES])
def test_example_runs_and_draws(path, tmp_path, monkeypatch):
    source = path.read_text()
    title, underline = _header(source)
    assert underline == "=" * len(title), f"{path.name}: the title's underline"
    assert "# %%" in source, f"{path.name}: no cells"

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.close("all")
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(path), run_name="__main__")
    pages = re.findall(r"IFrame\(\s*['\"]([^'\"]+)['\"]", source)
    assert plt.get_fignums() or pages, f"{path.name} drew no figure and embeds no page"
    for page in pages:
        assert "/" not in page, f"{path.name}: a page name is relative, in the cwd"
        written = tmp_path / page
        assert written.is_file(), f"{path.name} embeds {page} but did not write it"
        text = written.read_text()
        assert text.startswith("<!DOCTYPE html>") and "multibodyViewer" in text
