"""BLAS on one thread while the library matches a photo (shoreviz/matcher/threads.py, issue 20)."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from shoreviz.matcher.threads import blas_on_one_thread

USER_CHOICE = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def _blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


@pytest.fixture
def two_blas_threads(monkeypatch):
    for v in USER_CHOICE:
        monkeypatch.delenv(v, raising=False)
    np.ones((2, 2)) @ np.ones((2, 2))  # numpy's BLAS loaded
    if not _blas_threads():
        pytest.fail("no BLAS library found by threadpoolctl in this process")
    with threadpool_limits(limits=2, user_api="blas"):
        if set(_blas_threads()) != {2}:  # a BLAS built for, or started on, one core
            pytest.skip(f"BLAS will not run on two threads here ({_blas_threads()}): nothing to limit")
        yield


def test_blas_runs_on_one_thread_within_and_as_before_after(two_blas_threads):
    assert set(_blas_threads()) == {2}
    with blas_on_one_thread():
        assert set(_blas_threads()) == {1}
    assert set(_blas_threads()) == {2}


def test_the_users_choice_of_threads_stands(two_blas_threads, monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    with blas_on_one_thread():
        assert set(_blas_threads()) == {2}


@pytest.mark.parametrize("module, name", [("shoreviz.drone.pipeline", "correct"), ("shoreviz.ship.locate", "locate")])
def test_correct_and_locate_match_on_one_blas_thread(two_blas_threads, monkeypatch, module, name):
    """Both entry points of the library run their whole work within the limit (their first step,
    prepare, sees one thread), and leave the caller's pool as it was."""
    import importlib

    mod = importlib.import_module(module)
    seen = []

    def prepare(*a, **k):
        seen.append(_blas_threads())
        raise RuntimeError("stop here")

    monkeypatch.setattr(mod, "prepare", prepare)
    with pytest.raises(RuntimeError, match="stop here"):
        getattr(mod, name)("photo.jpg", "chart.000", *([None, None] if name == "locate" else []))
    assert seen and set(seen[0]) == {1}
    assert set(_blas_threads()) == {2}
