"""shoreviz/drone/rows.py: a row of piers matched half a spacing over, with the widths fitted to the gaps."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from shoreviz.drone.rows import row_shift_m

ROOT = Path(__file__).resolve().parents[1]
ENC = ROOT.parent / "shared" / "data" / "enc"


def _pier(x_m: float, angle_deg: float = 90.0, length_m: float = 12.0):
    a = np.radians(angle_deg)
    t = np.linspace(0.0, length_m, 7)[:, None]
    c = np.column_stack([x_m + t[:, 0] * np.cos(a), t[:, 0] * np.sin(a), np.zeros(len(t))])
    return SimpleNamespace(centre_enu=c)


def test_a_row_of_photo_fitted_piers_gives_its_normal_and_half_its_spacing():
    model = SimpleNamespace(structures=[_pier(4.4 * k, 93.0) for k in range(6)] + [_pier(1.0, 0.0)])  # and a quay
    widths = [SimpleNamespace(source="photo")] * 6 + [SimpleNamespace(source="photo")]
    model.structures[2].centre_enu = model.structures[2].centre_enu[::-1]  # one drawn from its tip
    normal, half = row_shift_m(model, widths)  # type: ignore[arg-type, misc]
    assert half == pytest.approx(2.2 * np.cos(np.radians(3.0)), abs=1e-6)
    assert abs(normal[0]) == pytest.approx(1.0, abs=0.01)  # across the piers (they run along y)
    # widths from the chart or the nominal ones make no row: only a fitted width can fit a gap
    fixed = [SimpleNamespace(source="nominal")] * 4 + [SimpleNamespace(source="photo")] * 3
    assert row_shift_m(model, fixed) is None  # type: ignore[arg-type]
    two = SimpleNamespace(structures=model.structures[:2])
    assert row_shift_m(two, widths[:2]) is None  # type: ignore[arg-type]


@pytest.mark.slow
def test_the_pier_row_matched_one_gap_over_is_ambiguous_with_the_truth_as_runner_up(tmp_path):
    # calibrate_trust.py --seed 5, scene 54: 7 piers 4.40 m apart, 1.46 m wide, charted as lines without
    # a width; the answer lies 0.85 deg off with every charted pier on a gap (widths fitted 2.92-2.97 m),
    # and the trust's own runner-up search found nothing (it was ok)
    if not sorted(ENC.glob("*/*.000")):
        pytest.skip(f"no shared charts under {ENC}")
    spec = importlib.util.spec_from_file_location("calibrate_trust", ROOT / "benchmarks" / "calibrate_trust.py")
    ct = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ct)  # type: ignore[union-attr]
    k, group, kind, task = next(t for t in ct.tasks(5, None) if t[0] == 54)
    assert kind == "pier_row"
    row = ct.run_one((k, group, kind, task, str(tmp_path), 5))
    assert max(abs(e) for e in row["error_deg"]) > 0.5  # the alias, as before
    assert row["status"] == "ambiguous", row
    assert "row of parallel structures" in row["runner_up_source"]
    assert max(abs(e) for e in row["runner_up_error_deg"]) < 0.05  # the runner-up is the truth
