"""The documentation's sources cover the package: every public name has a page to be on.

The built site itself (warnings as errors, the pages in Chromium) is ``make docs``'s and
tests/docs_site's; these checks need no build.
"""

from __future__ import annotations

import importlib
import runpy
import sys
from pathlib import Path

import multibody

DOCS = Path(__file__).resolve().parents[1] / "docs"
API = DOCS / "api"


def test_internals_page_is_up_to_date_with_the_modules():
    # docs/api/make_internals.py writes it; a new module must appear there
    made = runpy.run_path(str(API / "make_internals.py"))["page"]()
    assert (API / "internals.rst").read_text() == made, \
        "docs/api/internals.rst is stale: run python docs/api/make_internals.py"


def test_every_public_module_is_documented_with_its_members():
    text = "\n".join(p.read_text() for p in API.glob("*.rst") if p.name != "internals.rst")
    public = runpy.run_path(str(API / "make_internals.py"))["PUBLIC"]
    for name in public:
        assert f".. automodule:: {name}\n" in text, name
    for name in multibody.__all__:
        assert f"multibody.{name}" in text, name


def test_every_guide_is_in_the_toctree():
    index = (DOCS / "guides" / "index.md").read_text()
    for guide in (DOCS / "guides").glob("*.md"):
        if guide.name != "index.md":
            assert f"\n{guide.stem}\n" in index, guide.name


def test_every_model_module_name_is_on_the_models_page():
    text = (API / "models.rst").read_text()
    for name in ("multidof_holonomic", "mass_spring_damper", "n_link_pendulum_on_cart",
                 "chain_3d", "four_bar", "whipple_bicycle"):
        importlib.import_module(f"multibody.models.{name}")
        module = sys.modules[f"multibody.models.{name}"]   # the package binds the function
        for attr in module.__all__:
            assert attr == name or f"multibody.models.{name}.{attr}" in text, (name, attr)


def test_every_gallery_example_has_its_place_in_the_gallery_order():
    # docs/_ext/gallery_order.py orders the gallery from first steps to advanced
    order = runpy.run_path(str(DOCS / "_ext" / "gallery_order.py"))["ORDER"]
    examples = sorted(p.name for p in (DOCS.parent / "examples").glob("plot_*.py"))
    assert sorted(order) == examples
