"""The viewer page: one HTML file with three.js, the viewer script and the data inlined.

The page works from ``file://`` and inside an ``<iframe srcdoc>`` and makes
no request to any address: three.js (``static/three-bundle.min.js``, from
the npm package ``three``, MIT, see ``static/LICENSE``, bundled with its
OrbitControls into a classic script that defines ``THREE``), the viewer
(``static/viewer.js``) and the data are inline ``<script>`` elements, so
nothing is imported or fetched, and a Content-Security-Policy forbids any
request and runs only those scripts: it names each by its SHA-256 hash
(computed from the finished page), so markup that ever got into the page
(an inline ``<script>`` or an ``onclick=`` attribute) could not run. (An
iframe ``srcdoc`` inherits its host page's policy: one that allows inline
scripts, as notebook front ends do, is all the page needs.)

Examples
--------
>>> from multibody.viz import page
>>> page.b64(np.array([1.0], dtype='<f4'))
'AACAPw=='
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import numbers
import re
from functools import cache, lru_cache
from importlib import resources

import numpy as np

from .errors import VisualizationError

__all__ = ["render", "iframe", "b64", "three_version"]

# script-src is filled with the hashes of the page's own inline scripts (no 'unsafe-inline').
# worker-src blob:: the live page's re-simulation runs in a Worker made from its own
# generated script (a Blob), never from anything fetched.
_CSP = ("default-src 'none'; script-src {scripts}; style-src 'unsafe-inline'; "
        "img-src data: blob:; worker-src blob:")

# An inline script of the finished page: its attributes and its text, as the HTML parser
# reads them (none of the inlined texts holds '</script' or '<!--', which render checks).
_SCRIPT = re.compile(r"<script\b(?P<attributes>[^>]*)>(?P<text>.*?)</script", re.S | re.I)


def b64(array: np.ndarray) -> str:
    """The bytes of ``array`` in base64 (how the page carries numbers)."""
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


@cache
def _static(name: str) -> str:
    return resources.files("multibody.viz").joinpath("static", name).read_text("utf-8")


@lru_cache(maxsize=1)
def _three() -> str:
    code = _static("three-bundle.min.js")
    if "</script" in code.lower() or "<!--" in code:
        raise RuntimeError("three-bundle.min.js cannot be inlined: it contains '</script' "
                           "or '<!--'")
    return code


def three_version() -> str:
    """The vendored three.js version, e.g. ``'0.187.0'``."""
    return _static("THREE_VERSION").split()[0].split("@")[1]


def _json_in_script(data: dict) -> str:
    """``data`` as JSON that can be the text of a ``<script>`` element, whatever its strings.

    The HTML parser reads a script's text looking for ``</script``, and also
    for ``<!--`` and ``<script``, which switch it to states where ``</script>``
    no longer ends the element (a name like ``'<!--<script'`` would swallow
    the rest of the page). JSON has ``<``, ``>`` and ``&`` only inside
    strings, where ``\\u003c`` etc. mean the same, so none is left.

    Raises
    ------
    VisualizationError
        If ``data`` holds a number that is not finite (JSON has no NaN).
    """
    try:
        text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    except ValueError as error:
        raise VisualizationError(f"the page data hold a number that is not finite "
                                 f"(NaN or infinity), which JSON cannot carry: {error}") \
            from error
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _script_hashes(page: str) -> str:
    """The CSP sources (``'sha256-<base64>'``) of the scripts in ``page`` that run.

    A data block (``type="application/json"``) does not run, so it needs none.
    The browser hashes the text as its parser reads it (CR LF and CR become
    LF, NUL becomes U+FFFD), so the text is hashed that way too.
    """
    sources = []
    for script in _SCRIPT.finditer(page):
        if re.search(r"""type\s*=\s*["']?application/json""", script["attributes"], re.I):
            continue
        text = (script["text"].replace("\r\n", "\n").replace("\r", "\n")
                .replace("\0", "\ufffd"))
        digest = base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode()
        sources.append(f"'sha256-{digest}'")
    return " ".join(dict.fromkeys(sources)) or "'none'"


def render(data: dict) -> str:
    """The viewer page for ``data`` (see :meth:`multibody.viz.Scene.page_data`).

    ``data['code']``, the generated JavaScript (the poses; the equations of a
    live page), becomes an inline script of its own; the rest is JSON.

    Raises
    ------
    VisualizationError
        If ``data`` holds a number that is not finite.
    """
    viewer = _static("viewer.js")
    if "</script" in viewer.lower() or "<!--" in viewer:
        raise RuntimeError("viewer.js must not contain '</script' or '<!--'")
    data = dict(data)
    code = data.pop("code", "")
    if "</script" in code.lower() or "<!--" in code:
        raise RuntimeError("the generated JavaScript contains '</script' or '<!--'")
    replacements = {
        "{{CODE}}": code,
        "{{TITLE}}": html.escape(str(data.get("title", "multibody"))),
        "{{THREE}}": _three(),
        "{{DATA}}": _json_in_script(data),
        "{{VIEWER}}": viewer,
        "{{THREE_VERSION}}": three_version(),
    }
    # One pass, so that nothing substituted is substituted again; the policy last, from
    # the finished scripts (the template's one {{CSP}} comes before anything substituted).
    head, rest = _static("viewer.html").split("{{CSP}}")
    head, rest = (re.sub(r"\{\{[A-Z_]+\}\}", lambda m: replacements[m.group(0)], part)
                  for part in (head, rest))
    return head + _CSP.format(scripts=_script_hashes(rest)) + rest


_UNTRUSTED_NOTE = ("multibody animation: this output is hidden because the notebook is not "
                   "trusted. Run the cell again, or trust the notebook, to show it.")


def iframe(page: str, height: int = 560, title: str = "multibody", width: int | None = None) -> str:
    """``page`` inside an ``<iframe srcdoc>`` that may run scripts and nothing else.

    A front end that does not trust the output (JupyterLab and Notebook 7 with
    a notebook run elsewhere) strips the iframe and the script; the note the
    script would have removed then says why nothing shows.

    ``width`` in pixels (default: all the width there is).

    Raises
    ------
    VisualizationError
        If ``height`` or ``width`` is not a positive integer (pixels).
    """
    for what, value in (("height", height), ("width", width)):
        if value is None and what == "width":
            continue
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value <= 0:
            raise VisualizationError(f"{what} must be a positive whole number of pixels, "
                                     f"not {value!r}")
    size = "100%" if width is None else f"{int(width)}px"
    # In a <div>: IPython warns about HTML that starts with an <iframe>.
    return (f'<div class="multibody-viewer"><div class="multibody-untrusted">{_UNTRUSTED_NOTE}'
            '</div><script>document.currentScript.previousElementSibling.remove();</script>'
            f'<iframe title="{html.escape(title)}" '
            f'sandbox="allow-scripts" style="width: {size}; height: {int(height)}px; '
            f'border: 0; display: block;" srcdoc="{html.escape(page, quote=True)}">'
            '</iframe></div>')
