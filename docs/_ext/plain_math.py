"""Math shown as its TeX source, so that no page loads MathJax from the network.

The site is built and read offline (no CDN). The few formulas (in module docstrings) are
short enough to read as written: inline as code, displayed as a preformatted block.
"""

from __future__ import annotations

from html import escape

from docutils import nodes


def _inline(self, node):
    self.body.append(f'<code class="math">{escape(node.astext())}</code>')
    raise nodes.SkipNode


def _block(self, node):
    self.body.append(f'<pre class="math">{escape(node.astext())}</pre>\n')
    raise nodes.SkipNode


def setup(app):
    app.add_html_math_renderer("plain", (_inline, None), (_block, None))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
