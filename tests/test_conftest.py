"""The shared-data guard itself: a skip for a developer without ../shared/data, a failure under CI."""

import pytest
from conftest import need


def test_need_returns_an_existing_path(tmp_path):
    assert need(tmp_path) == tmp_path


def test_need_skips_without_ci(tmp_path, monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="shared data not found"):
        need(tmp_path / "missing")


@pytest.mark.parametrize("value", ["1", "true"])
def test_need_fails_under_ci(tmp_path, monkeypatch, value):
    monkeypatch.setenv("CI", value)
    with pytest.raises(pytest.fail.Exception, match="shared data not found in CI: .*missing"):
        need(tmp_path / "missing")
