"""The built documentation site (``make docs``): skipped while it is not built."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "viz"))

SITE = Path(__file__).resolve().parents[2] / "docs" / "_build" / "html"


@pytest.fixture(scope="session")
def site() -> Path:
    """The built site's folder; the tests skip when there is none (``make docs`` builds it)."""
    if not (SITE / "index.html").exists():
        pytest.skip("the documentation site is not built: `make docs` builds and tests it")
    return SITE


@pytest.fixture(scope="module")
def browser():
    """Debian's Chromium via Playwright (as the viewer's browser tests).

    Module-scoped: Playwright's sync API runs one instance at a time, so this one
    ends before tests/viz's session browser starts in the same ``pytest`` run.
    """
    import chromium
    from helpers import in_ci

    if not chromium.available():
        if in_ci():
            pytest.fail(f"no Chromium at {chromium.CHROMIUM} (CI must run the browser tests)")
        pytest.skip(f"no Chromium at {chromium.CHROMIUM}")
    with chromium.launched() as browser:
        yield browser
