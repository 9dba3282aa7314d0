"""The page's Content-Security-Policy runs its own inline scripts and nothing inserted into it."""

from __future__ import annotations

import base64
import hashlib
import re
from html.parser import HTMLParser

import chromium
import pytest


class _Scripts(HTMLParser):
    """The page's scripts and its policy, as Python's own HTML parser reads them."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.scripts, self.policy, self._open = [], None, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "meta" and attrs.get("http-equiv") == "Content-Security-Policy":
            self.policy = attrs["content"]
        if tag == "script":
            self._open = (attrs.get("type"), [])

    def handle_data(self, data):
        if self._open is not None:
            self._open[1].append(data)

    def handle_endtag(self, tag):
        if tag == "script" and self._open is not None:
            self.scripts.append((self._open[0], "".join(self._open[1])))
            self._open = None


def _parsed(text: str) -> _Scripts:
    parser = _Scripts()
    parser.feed(text)
    parser.close()
    return parser


@pytest.mark.parametrize("live", [False, True])
def test_script_src_is_the_hashes_of_the_pages_scripts(seed, live):
    parsed = _parsed(seed.scene.to_html(live=live, autoplay=False))
    directives = dict(d.strip().split(" ", 1) for d in parsed.policy.split(";"))
    sources = directives["script-src"].split()
    assert "'unsafe-inline'" not in sources and "'unsafe-eval'" not in sources
    running = [text for kind, text in parsed.scripts if kind != "application/json"]
    assert len(running) == 3                         # three.js, the generated code, the viewer
    expected = {"'sha256-" + base64.b64encode(hashlib.sha256(t.encode()).digest()).decode()
                + "'" for t in running}
    assert set(sources) == expected
    assert directives["default-src"] == "'none'"


_INJECTED = ('<script>window.injected = "script";</script>'
             '<div id="mb-injected" onclick="window.injected = \'onclick\'" '
             'style="position: fixed; left: 0; top: 0; width: 40px; height: 40px; '
             'z-index: 99">x</div>'
             '<svg onload="window.injected = \'onload\'"></svg>')


@pytest.fixture(scope="module")
def page_text(seed):
    return seed.scene.to_html(axes_arrow_length=1.0, autoplay=True)


def test_page_runs_and_plays_under_the_policy(browser, page_text, tmp_path):
    path = tmp_path / "page.html"
    path.write_text(page_text, encoding="utf-8")
    watched = chromium.open_page(browser, path.as_uri())
    try:
        page = watched.page
        page.wait_for_function("multibodyViewer.time() > 0.2", timeout=20000)
        assert page.evaluate("multibodyViewer.playing()")
        assert page.evaluate("document.getElementById('mb-error').textContent") == ""
        assert watched.console_errors == []             # a refused script is an error here
    finally:
        watched.page.close()


def test_inserted_markup_runs_no_script(browser, page_text, tmp_path):
    """An inline <script>, an onclick and an onload put into the page do nothing."""
    assert page_text.count("<body>") == 1
    path = tmp_path / "injected.html"
    path.write_text(page_text.replace("<body>", "<body>" + _INJECTED), encoding="utf-8")
    watched = chromium.open_page(browser, path.as_uri())
    try:
        page = watched.page
        page.click("#mb-injected")
        page.wait_for_function("multibodyViewer.time() > 0.2", timeout=20000)   # still plays
        assert page.evaluate("window.injected === undefined")
        refused = [text for text in watched.console_errors
                   if re.search(r"Content Security Policy", text)]
        assert len(refused) >= 3, watched.console_errors     # each of the three was refused
    finally:
        watched.page.close()


@pytest.mark.parametrize("text", ["window.ran = 1;\r\n", "window.ran = 1;\r//\r",
                                  "window.ran = 1; // \0", "window.ran = 1; // \u00e9\u2713"])
def test_the_hash_is_the_one_the_browser_computes(browser, tmp_path, text):
    """The script text as the HTML parser hands it over (line ends, NUL, non-ASCII)."""
    from multibody.viz.page import _script_hashes

    body = f"<script>{text}</script>"
    path = tmp_path / "one.html"
    path.write_bytes(("<!DOCTYPE html><html><head><meta charset='utf-8'>"
                      '<meta http-equiv="Content-Security-Policy" content="script-src '
                      f'{_script_hashes(body)}"></head><body>{body}</body></html>')
                     .encode())
    page = browser.new_page()
    try:
        page.goto(path.as_uri())
        assert page.evaluate("window.ran") == 1
    finally:
        page.close()
