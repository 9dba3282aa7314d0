"""The gallery's 3D pages: the HTML files examples write, kept beside their gallery pages.

An example writes its offline page with ``scene.save_html('NAME.html')`` into the folder
sphinx-gallery runs it in (``examples/``) and shows it with
``IFrame('NAME.html', width='100%', height=480)``. :func:`collect_pages` (a sphinx-gallery
``reset_modules`` callable, run after each example) moves those files into the gallery's
source folder (``docs/gallery/``, generated), and at the end of an HTML build they are
copied beside the gallery's pages (``_build/html/gallery/``), so the iframe plays offline.
"""

from __future__ import annotations

import shutil
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
EXAMPLES = HERE.parent / "examples"
GALLERY = HERE / "gallery"


def collect_pages(gallery_conf, fname, when):
    """Move the HTML pages an example wrote in ``examples/`` into ``docs/gallery/``."""
    if when != "after":
        return
    GALLERY.mkdir(exist_ok=True)
    for page in EXAMPLES.glob("*.html"):
        shutil.move(str(page), GALLERY / page.name)


def _copy_pages(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    target = Path(app.outdir) / "gallery"
    target.mkdir(parents=True, exist_ok=True)
    for page in GALLERY.glob("*.html"):
        if (GALLERY / f"{page.stem}.rst").exists():    # would replace the example's own page
            raise RuntimeError(f"{page.name}: an example's 3D page may not have the name of a "
                               f"gallery page; call it e.g. {page.stem}_scene.html")
        shutil.copy2(page, target / page.name)


def setup(app):
    app.connect("build-finished", _copy_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
