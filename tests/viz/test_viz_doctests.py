"""The examples in the viz docstrings run."""

import doctest
import importlib

import pytest

MODULES = ["shapes", "visualization_frame", "scene", "page", "seed_scene"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"multibody.viz.{name}")
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0
