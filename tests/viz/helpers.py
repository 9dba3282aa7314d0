"""Helpers the viz tests share: optional dependencies that CI must have, and the page's data."""

from __future__ import annotations

import html
import importlib
import json
import os
import re
from types import ModuleType

import pytest


def in_ci() -> bool:
    """Whether the tests run in CI (the ``CI`` environment variable is set and not empty)."""
    return bool(os.environ.get("CI"))


def require(module: str, reason: str = "") -> ModuleType:
    """Import ``module``; skip the test without it, but fail in CI, where a skip hides a gap.

    Like :func:`pytest.importorskip`, usable at module level or in a test or fixture.
    """
    try:
        return importlib.import_module(module)
    except ImportError as error:
        message = f"could not import {module!r}: {error}" + (f" ({reason})" if reason else "")
        if in_ci():     # CI installs '.[test]': a missing module is a broken setup
            pytest.fail(message + " -- in CI this is a failure, not a skip", pytrace=False)
        pytest.skip(message, allow_module_level=True)


_DATA = re.compile(r'<script type="application/json" id="mb-data">(.*?)</script>', re.S)


def viewer_data(text: str) -> dict:
    """The JSON a viewer page carries, from the page or from an ``<iframe srcdoc>`` of it."""
    source = re.search(r'srcdoc="([^"]*)"', text)
    if source:
        text = html.unescape(source.group(1))
    return json.loads(_DATA.search(text).group(1))
