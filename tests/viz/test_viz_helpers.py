"""The test helpers themselves: a missing module skips locally and fails in CI."""

import pytest
from helpers import require, viewer_data


def test_require_skips_without_ci_and_fails_in_ci(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="no_such_module_for_multibody"):
        require("no_such_module_for_multibody")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="in CI this is a failure"):
        require("no_such_module_for_multibody")
    assert require("json").__name__ == "json"


def test_viewer_data_from_a_page_and_from_an_iframe(seed):
    page = seed.scene.to_html()
    assert viewer_data(page) == viewer_data(seed.scene.to_iframe())
    assert viewer_data(page)["title"] == "multidof holonomic"
