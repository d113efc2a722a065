"""The trust decision alone, replayed on stored inputs: its CPU time and its exact result.

    python benchmarks/replay_trust.py capture CASES.pkl [--photos 6] [--seed 3]
    python benchmarks/replay_trust.py replay CASES.pkl [--repeats 5] [--json OUT.json]

``capture`` corrects bench_trust's photos (bench_correct's, 5472 x 3648) and stores the inputs
of each :func:`shoreviz.matcher.trust.assess_trust` call (the edge map included: about 150 MB a
photo). ``replay`` runs the decision on them ``--repeats`` times after one warm-up, in CPU
seconds (every stage timer on time.process_time, as bench_trust's ``--clock cpu``), and prints
per photo the medians of the decision and of its parts and a digest of its result (the JSON
form without timings); ``--json`` writes the results and the valley profiles, to compare two
versions of the code field by field: ``replay`` imports shoreviz from ``PYTHONPATH`` (a copy
of another commit's tree there), so run it once per version, alternating.

Use it for the results, and bench_trust for the times: its process holds little besides the
stored inputs, so the decision's megabyte temporaries cost page faults there (about 8000 a
photo on main at 16cb9e3) that a ``correct`` run, whose heap the photo's arrays have grown,
does not pay (0-19 a decision: three of bench_trust's photos, three runs each); its times overstate what fewer
allocations would save.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pickle
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def capture(out: Path, n: int, seed: int) -> None:
    sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks")]
    from bench_correct import photos

    import shoreviz.drone.pipeline as pipeline
    from shoreviz.drone.pipeline import CorrectParams, correct

    real = pipeline.assess_trust
    seen: list = []

    def spy(*args, **kwargs):
        seen.append((args, kwargs))
        return real(*args, **kwargs)

    pipeline.assess_trust = spy
    cases = []
    with tempfile.TemporaryDirectory(prefix="replay-trust-") as tmp:
        for sp, chart in photos(Path(tmp), n, seed):
            seen.clear()
            correct(sp.path, chart, CorrectParams(shore_height_m=0.0))
            if seen:
                cases.append({"name": Path(sp.path).name, "args": seen[-1]})
    out.write_bytes(pickle.dumps(cases))
    print(f"{len(cases)} decisions stored in {out}")


def replay(path: Path, repeats: int, out: Path | None) -> None:
    time.perf_counter = time.process_time  # type: ignore[assignment]  # the decision's stage timers
    from shoreviz.matcher.trust import assess_trust

    rows = {}
    for case in pickle.loads(path.read_bytes()):
        args, kwargs = case["args"]
        assess_trust(*args, **kwargs)  # warm-up
        secs, parts = [], []
        for _ in range(repeats):
            t0 = time.process_time()
            trust = assess_trust(*args, **kwargs)
            secs.append(time.process_time() - t0)
            parts.append(trust.timings_s)
        d = trust.as_dict()
        d.pop("timings_s", None)
        digest = hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]
        med = {k: statistics.median(p[k] for p in parts) for k in parts[0]}
        print(f"{case['name']:<16} {trust.status!s:<11} trust {statistics.median(secs):.4f}  "
              + " ".join(f"{k} {v:.4f}" for k, v in med.items()) + f"  {digest}", flush=True)
        rows[case["name"]] = {"trust": d, "valleys": [(v.offsets_deg.tolist(), v.cost.tolist()) for v in trust.valleys]}
    if out is not None:
        out.write_text(json.dumps(rows))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("capture", "replay"))
    ap.add_argument("cases", type=Path)
    ap.add_argument("--photos", type=int, default=6)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    if a.what == "capture":
        capture(a.cases, a.photos, a.seed)
    else:
        replay(a.cases, a.repeats, a.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
