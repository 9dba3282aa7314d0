"""Fixtures of the viz tests: the seed's model, system and scene; a browser."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import chromium
from helpers import in_ci


@pytest.fixture(scope="session")
def seed():
    """The seed model, its System and its Scene (don't change them: make your own)."""
    from multibody.models.multidof_holonomic import derive, multidof_holonomic
    from multibody.viz.seed_scene import scene

    model = derive()
    system = multidof_holonomic(model)
    return SimpleNamespace(model=model, system=system, scene=scene(model, system))


@pytest.fixture(scope="session")
def seed_page(seed, tmp_path_factory) -> Path:
    """The seed's viewer page: axes, trails of the bob and of B's mass centre, paused at 0."""
    path = tmp_path_factory.mktemp("viewer") / "seed.html"
    seed.scene.save_html(path, axes_arrow_length=1.0, trails=["bob", seed.model.Bo],
                         autoplay=False)
    return path


@pytest.fixture(scope="session")
def browser():
    """Debian's Chromium via Playwright; the tests skip only if it is not installed."""
    if not chromium.available():
        if in_ci():  # CI installs it (.ci/run): a skip there would hide a gap
            pytest.fail(f"no Chromium at {chromium.CHROMIUM} in CI")
        pytest.skip(f"no Chromium at {chromium.CHROMIUM}: run `apt-get install chromium` "
                    "(make test does, as root) or set MULTIBODY_CHROMIUM")
    with chromium.launched() as browser:
        yield browser
