"""benchmarks/calibrate_trust.py: a scene run twice in one process gives the same result.

Its workers run many scenes each, and ``--scene K --repeat N`` runs one scene again: nothing may
carry from one run to the next. Two things did (docs/background/trust.md, "Calibration: the
drone"): the harbour scenes moved the camera by rewriting their task's pose (a second run moved
it again), and the photo noise came from OpenCV's process-wide generator (a second render of
the same scene and seed had other noise).
"""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from shoreviz.cameras.frame import FC6310R
from shoreviz.synthetic.drone import RenderParams, render

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"


@pytest.fixture(scope="module")
def ct():
    spec = importlib.util.spec_from_file_location("calibrate_trust", ROOT / "benchmarks" / "calibrate_trust.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def tasks(ct):
    """The benchmark's tasks of seed 0 (they need the shared charts for their chart views)."""
    if not sorted(ENC.glob("*/*.000")):
        pytest.skip(f"no shared charts under {ENC}")
    return list(ct.tasks(0, None))


def _task(tasks, kind: str):
    """The first task of a kind."""
    return next(t for t in tasks if t[2] == kind)


@pytest.mark.parametrize("kind", ["pier_row", "parallel", "straight", "curved_shore"])
def test_a_scene_built_twice_is_the_same_and_leaves_its_task_alone(ct, tasks, kind, tmp_path):
    k, group, kind, spec = _task(tasks, kind)
    before = dict(spec)
    scene1, chart1, pose1 = ct._scene(kind, spec, tmp_path)
    scene2, chart2, pose2 = ct._scene(kind, spec, tmp_path)
    assert spec == before
    assert pose1 == pose2
    if kind in ("pier_row", "parallel"):  # the camera over the water in front of the quay, not at the task's pose
        assert pose1 != spec["pose"]
    assert [g.wkt for g in scene1.land] == [g.wkt for g in scene2.land]


def test_a_render_does_not_depend_on_the_renders_before_it(ct, tasks, tmp_path):
    _, _, kind, spec = _task(tasks, "pier_row")
    scene, _, pose = ct._scene(kind, spec, tmp_path)
    cam = dataclasses.replace(FC6310R, width_px=684, height_px=456, fx_px=458.75, fy_px=457.93, cx_px=0.0,
                              cy_px=0.0)  # the paper's camera at 1/8 of its size: fast
    params = RenderParams()
    first = render(scene, cam, pose, params, np.random.default_rng(3))
    render(scene, cam, pose, params, np.random.default_rng(4))  # another photo in between
    again = render(scene, cam, pose, params, np.random.default_rng(3))
    assert np.array_equal(first, again)
    other = render(scene, cam, pose, params, np.random.default_rng(4))
    assert not np.array_equal(first, other)  # the noise is the seed's, not one pattern for every photo


@pytest.mark.slow
def test_a_scene_run_twice_in_one_process_gives_the_same_row(ct, tasks, tmp_path):
    """``calibrate_trust.py --scene K --repeat 2`` on a finger-pier row (such rows, scenes 60 and 75
    of seed 0, moved from ``degenerate`` to ``ambiguous`` on their second run)."""
    k, group, kind, spec = _task(tasks, "pier_row")
    rows = [ct.run_one((k, group, kind, spec, str(tmp_path), 0)) for _ in range(2)]
    for r in rows:
        r.pop("seconds")
        r.pop("trust_seconds", None)
    assert rows[0] == rows[1]
