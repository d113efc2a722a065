"""Each example in examples/ runs (exit 0) and leaves a recording holding what it talks about."""

import itertools
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ENC, need
from rerun.chunk import RrdReader

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str, *args: str) -> str:
    p = subprocess.run([sys.executable, str(ROOT / "examples" / script), *args], capture_output=True, text=True,
                       timeout=600, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def _entities(path: Path) -> set[str]:
    assert path.is_file(), path
    reader = RrdReader(path)
    assert reader.blueprints() or "evaluation" in path.name, f"{path}: no blueprint"
    return {c.entity_path for c in reader.store().stream().to_chunks()}


def _log_text(path: Path) -> str:
    out = []
    # timed rows only: what the viewer's log view lists (a static row would hide the others)
    for c in RrdReader(path).store().stream().filter(content="/log", has_timeline="iteration").to_chunks():
        rb = c.to_record_batch()
        for name in rb.schema.names:
            if name.endswith(":text"):
                out += [v[0] if isinstance(v, list) else v for v in rb.column(name).to_pylist()]
    return "\n".join(map(str, out))


@pytest.mark.slow
def test_inspect_match(tmp_path):
    need(ENC / "US5MD1MC" / "US5MD1MC.000")
    rec = tmp_path / "inspect_match.rrd"
    out = _run("inspect_match.py", "--recording", str(rec))
    ents = _entities(rec)
    for e in ("/photo", "/photo/edges", "/photo/enc/initial", "/photo/enc/best", "/photo/enc/found",
              "/photo/enc/radius", "/stats/radius_px", "/stats/n_found", "/corrections/yaw_deg"):
        assert e in ents, e
    # the table read back from the recording: one row per iteration, the radius halving each level
    rows = [ln.split() for ln in out.splitlines() if ln[:3].strip().isdigit()]
    assert len(rows) >= 5
    radii = [float(r[2]) for r in rows]
    assert all(b < a for a, b in itertools.pairwise(radii))
    assert "status ok" in out


@pytest.mark.slow
def test_diagnose_straight_pier(tmp_path):
    out = _run("diagnose_straight_pier.py", "--out", str(tmp_path))
    a, b = tmp_path / "diagnose_straight_pier.rrd", tmp_path / "diagnose_straight_pier_bend.rrd"
    for path in (a, b):
        ents = _entities(path)
        # the answer's chart line: the refined one, or the last level's when the refinement was rejected
        assert "/photo/enc/refined" in ents or "refine_rejected" in _log_text(path), path.name
        for e in ("/photo", "/photo/enc/best", "/photo/shape/simplified", "/std/roll_deg", "/shape/direction_spread",
                  "/params"):
            assert e in ents, (path.name, e)
    log_a, log_b = _log_text(a), _log_text(b)
    assert "straight_shoreline" in log_a and "weakly_observable" in log_a and "status degenerate" in log_a
    assert "straight_shoreline" not in log_b and "status ok" in log_b
    assert "weakest direction" in out and "STRAIGHT" in out


@pytest.mark.slow
def test_flight(tmp_path):
    need(ENC / "US5MD1MC" / "US5MD1MC.000")
    need(ENC / "US5WA22M" / "US5WA22M.000")
    rec = tmp_path / "evaluation.rrd"
    out = _run("flight.py", "--out", str(tmp_path / "flight"), "--recording", str(rec))
    ents = _entities(rec)
    assert "/evaluation" in ents and "/differences/corrected/yaw_deg" in ents
    assert "yaw (corrected)" in out and "roll (source)" in out
    assert len(list((tmp_path / "flight" / "batch" / "recordings").glob("*.rrd"))) == 4
    assert (tmp_path / "flight" / "refs.csv").read_text().count("\n") == 5


@pytest.mark.slow
def test_real_beach(tmp_path):
    from conftest import SHARED

    need(SHARED / "data" / "real" / "narrabeen" / "truth.csv")
    out = _run("real_beach.py", "--out", str(tmp_path))
    rec = tmp_path / "narrabeenFrames0001.rrd"
    ents = _entities(rec)
    for e in ("/photo", "/photo/enc/initial", "/photo/enc/best", "/photo/horizon/predicted", "/photo/horizon/boundary"):
        assert e in ents, e
    assert "horizon_not_sharp" in _log_text(rec)  # Narrabeen's haze edge is never the horizon
    first = out.splitlines()[0]
    assert first.startswith("narrabeenFrames0001.jpg: status "), first
    if "status ok" in first:  # never a wrong ok: the GCP truth is loose, 1 deg (the data's README)
        assert float(first.split("answer ")[1].split(" deg")[0]) <= 1.0, first
