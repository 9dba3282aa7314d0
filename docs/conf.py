"""Sphinx configuration of multibody's documentation site (``make docs``).

Built offline with warnings as errors and nitpicky cross references. There is
no intersphinx: its inventories cannot be fetched at build time here, so the
names of other projects (NumPy, SymPy, SciPy, pandas, xarray, ...) are shown
as code, not linked (``nitpick_ignore_regex`` below lists them).
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE / "_ext"))

import multibody  # noqa: E402

# cyipopt logs every callback at INFO: not for the build log. (distributed's INFO lines of
# the Dask example stay: distributed sets its own loggers' levels when it is imported.)
logging.getLogger("cyipopt").setLevel(logging.WARNING)

os.environ.setdefault("MULTIBODY_PROGRESS", "0")    # no progress bars in the gallery's output

project = "multibody"
author = "the multibody authors"
copyright = "2026, the multibody authors"
release = multibody.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_copybutton",
    "sphinx_design",
    "sphinx_gallery.gen_gallery",
    "gallery_pages",
    "short_refs",
    "plain_math",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "gallery/*.ipynb", "gallery/*.py", "**/*.codeobj.json"]
templates_path = ["_templates"]

nitpicky = True
# Other projects' names: no inventories offline (see the module docstring).
_EXTERNAL = "|".join([
    "np", "numpy", "sm", "sympy", "me", "scipy", "pd", "pandas", "xr", "xarray", "matplotlib",
    "mpl", "dask", "distributed", "cyipopt", "control", "IPython", "playwright", "ctypes",
    "os", "pathlib", "typing", "collections", "concurrent", "threading", "tempfile", "math",
    "open", "subprocess", "io", "types", "numbers", "enum", "abc", "_io", "contextlib"])
# Builtins and typing's words as numpydoc's type fields and annotations give them.
_WORDS = "|".join([
    "array_like", "array-like", "callable", "optional", "default", "iterable", "sequence",
    "mapping", "dict-like", "path-like", "file-like", "scalar", "any", "None", "Any", "Self",
    "T", "K", "V", "Path", "PathLike", "Callable", "Iterable", "Iterator", "Sequence",
    "Mapping", "MutableMapping", "Hashable", "Collection", "Literal", "TypeAlias", "Protocol",
    "NDArray", "ArrayLike", "Generator"])
# SymPy's, NumPy's, pandas', xarray's, matplotlib's and Dask's classes by their short names.
_CLASSES = "|".join([
    "Symbol", "Expr", "Basic", "Function", "Matrix", "MutableDenseMatrix", "ImmutableMatrix",
    "ReferenceFrame", "Point", "Particle", "RigidBody", "KanesMethod", "LagrangesMethod",
    "Integral", "Relational", "Derivative", "AppliedUndef", "UndefinedFunction", "Vector",
    "ndarray", "DataFrame", "Series", "Dataset", "DataArray", "Figure", "Axes", "Client",
    "StateSpace"])
nitpick_ignore_regex = [
    ("py:.*", rf"({_EXTERNAL})\b.*"),
    ("py:.*", rf"({_WORDS})"),
    ("py:class", rf"({_CLASSES})"),
    # private names (a base class, a type variable) and modules of data tables
    ("py:.*", r"multibody(\.\w+)*\._\w+.*|multibody\.viz\.checked\.T|_\w+"),
]

# autodoc and numpydoc
autodoc_default_options = {"show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"          # the numpydoc sections say the types, in words
autosummary_generate = True
numpydoc_show_class_members = False  # autodoc's :members: lists them once
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_attributes_as_param_list = False   # an Attributes section gives link targets

myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# the gallery: examples/plot_*.py run at build time (docs/_ext/gallery_pages.py keeps
# the 3D pages they write beside their gallery pages)
sphinx_gallery_conf = {
    "examples_dirs": ["../examples"],
    "gallery_dirs": ["gallery"],
    "filename_pattern": "/plot_",
    "ignore_pattern": r"(^|/)(?!plot_)[^/]*\.py$",   # only plot_*.py (the others are scripts)
    "capture_repr": ("_repr_html_", "__repr__"),
    "reset_modules": ("matplotlib", "gallery_pages.collect_pages"),
    "reset_modules_order": "both",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "gallery_order.GalleryOrder",
    "abort_on_example_error": True,
    "show_memory": False,
    "min_reported_time": 1,
}

html_math_renderer = "plain"     # docs/_ext/plain_math.py: no MathJax from a CDN
html_theme = "furo"
html_title = f"multibody {release}"
html_static_path = ["_static"]
html_show_sourcelink = False
copybutton_prompt_text = r">>> |\.\.\. |\$ "
copybutton_prompt_is_regexp = True
