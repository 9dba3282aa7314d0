"""The built site in headless Chromium: pages load clean and offline, the 3D pages draw.

Opens the index, three gallery pages and a gallery page with an embedded viewer page:
no console errors, no request for anything but local files (the site is read offline),
and the embedded viewer's canvas has pixels drawn.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

LOCAL = ("file:", "data:", "blob:", "about:")


def visit(browser, path: Path):
    """Open ``path``; return the page, its console errors and its non-local requests."""
    page = browser.new_page(viewport={"width": 1200, "height": 900})
    errors, remote = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on("request", lambda r: None if r.url.startswith(LOCAL) else remote.append(r.url))
    page.goto(path.as_uri(), wait_until="load")
    return page, errors, remote


def gallery_pages(site: Path) -> list[Path]:
    return sorted((site / "gallery").glob("plot_*.html"),
                  key=lambda p: (p.name.endswith("_scene.html"), p.name))


def embedded(page_path: Path) -> list[str]:
    """The local HTML files a gallery page embeds in iframes."""
    return re.findall(r'<iframe[^>]*src="([^"]+\.html)"', page_path.read_text())


def test_index_and_three_gallery_pages_load_offline_without_errors(site, browser):
    pages = [site / "index.html", site / "gallery" / "index.html"]
    pages += [p for p in gallery_pages(site) if not p.name.endswith("_scene.html")][:3]
    assert len(pages) >= 4, "the gallery has fewer than two example pages"
    for path in pages:
        page, errors, remote = visit(browser, path)
        assert page.title(), path
        page.wait_for_timeout(300)
        assert errors == [], f"{path.name}: console errors {errors}"
        assert remote == [], f"{path.name}: requests that leave the local files {remote}"
        page.close()


def test_api_reference_and_index_list_the_public_names(site):
    genindex = (site / "genindex.html").read_text()
    for name in ("System", "integrate", "Trajectory", "LinearModel", "Scene", "save_html",
                 "Event", "optimal_control", "sweep"):
        assert f">{name}" in genindex or f"{name}()" in genindex, name
    system = (site / "api" / "system.html").read_text()
    assert 'id="multibody.System.integrate"' in system
    assert 'id="multibody.System.linearize"' in system


def test_an_embedded_3d_page_draws(site, browser):
    hosts = [p for p in gallery_pages(site) if not p.name.endswith("_scene.html")
             and embedded(p)]
    assert hosts, "no gallery page embeds a 3D page"
    host = hosts[0]
    for src in embedded(host):
        assert (host.parent / src).exists(), f"{host.name} embeds {src}, not copied beside it"
    page, errors, remote = visit(browser, host)
    frame = page.wait_for_selector("iframe").content_frame()
    frame.wait_for_function("window.multibodyViewer !== undefined", timeout=30000)
    frame.evaluate("window.multibodyViewer.pause(); "
                   "window.multibodyViewer.renderAt(window.multibodyViewer.duration / 2)")
    page.locator("iframe").first.scroll_into_view_if_needed()
    canvas = frame.locator("#mb-canvas")
    pixels = np.asarray(Image.open(io.BytesIO(canvas.screenshot())).convert("RGB"))
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    colours = np.unique(pixels.reshape(-1, 3), axis=0)
    assert len(colours) > 50, f"the viewer's canvas is blank ({len(colours)} colours)"
    assert errors == [], f"{host.name}: console errors {errors}"
    assert remote == [], f"{host.name}: requests that leave the local files {remote}"
    page.close()


@pytest.mark.parametrize("name", ["installation", "tutorial", "pydy", "how-it-works",
                                  "performance", "command-line"])
def test_the_guides_are_built(site, name):
    assert (site / "guides" / f"{name}.html").exists()


def test_every_embedded_page_is_beside_its_gallery_page(site):
    hosts = [p for p in gallery_pages(site) if not p.name.endswith("_scene.html")]
    for host in hosts:
        for src in embedded(host):
            assert (host.parent / src).is_file(), f"{host.name} embeds {src}: not in the site"
