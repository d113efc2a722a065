"""Accuracy against reference angles: the paper's Table 3 (section 3.4).

Results (the JSON of ``correct``, or a batch's ``results/``) are joined with reference
angles by photo file name. For each angle the differences d = angle - reference (yaw
wrapped to -180..180) give the paper's statistics: the minimum and maximum of |d|, the
mean of d and its sample standard deviation (n - 1; none for a single photo), once for the
source angles (the photo's metadata) and once for the corrected ones, over the same photos:
those whose status is in ``statuses`` (default ``ok``, as the paper's Table 3 leaves out its
photo 5, whose straight shoreline the shape check would have flagged). The paper's "80%
corrected correctly" is :attr:`Evaluation.n_within` of :attr:`Evaluation.n_selected`: photos
of those statuses whose every corrected angle is within ``tolerance_deg`` of the reference (the
same photos as the statistics, and those of the statuses without a correction: ``--statuses
ok,failed`` counts the failures as not corrected).
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geo.frames import wrap_deg
from .reference import read_references

ANGLES = ("yaw_deg", "pitch_deg", "roll_deg")
KINDS = ("source", "corrected")
STAT_COLUMNS = ("angle", "kind", "n", "min_abs_deg", "max_abs_deg", "mean_deg", "std_deg")


@dataclass(frozen=True)
class AngleStats:
    """Table 3 statistics of one angle's differences from the reference (source or corrected)."""

    angle: str
    kind: str  # "source" or "corrected"
    n: int
    min_abs_deg: float | None
    max_abs_deg: float | None
    mean_deg: float | None
    std_deg: float | None

    def as_dict(self) -> dict:
        """The JSON form."""
        return {c: getattr(self, c) for c in STAT_COLUMNS}


@dataclass(frozen=True)
class Evaluation:
    """The accuracy analysis of a batch against reference angles (the paper's Table 3)."""

    stats: tuple[AngleStats, ...]
    photos: tuple[dict, ...]  # per joined photo: name, status, source and corrected differences
    statuses: tuple[str, ...]  # the statuses counted in the statistics
    n_joined: int
    n_within: int  # joined photos of the counted statuses with every corrected angle within the tolerance
    tolerance_deg: float
    no_result: tuple[str, ...]  # references without a result
    n_unreferenced: int  # results without a reference
    n_selected: int  # joined photos of the counted statuses (n_within is out of these)

    def as_dict(self) -> dict:
        """The JSON form: statistics and per-photo differences."""
        return {"stats": [s.as_dict() for s in self.stats], "photos": list(self.photos),
                "statuses": list(self.statuses), "n_joined": self.n_joined, "n_selected": self.n_selected,
                "n_within": self.n_within,
                "tolerance_deg": self.tolerance_deg, "no_result": list(self.no_result),
                "n_unreferenced": self.n_unreferenced}

    def stats_csv(self) -> str:
        """The statistics as CSV text."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=STAT_COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(s.as_dict() for s in self.stats)
        return buf.getvalue()


def load_results(folder: str | os.PathLike) -> dict[str, dict]:
    """{photo file name: result} of every result JSON under ``folder``."""
    return {name: data for name, (_, data) in result_files(folder).items()}


def result_files(folder: str | os.PathLike) -> dict[str, tuple[Path, dict]]:
    """{photo file name: (its result file, the result)} of every result JSON under ``folder``: the
    files :func:`evaluate` reads (other JSON files under it are not results and are left out)."""
    p = Path(folder)
    if not p.is_dir():
        raise InputError(f"{p}: not a folder of results")
    results: dict[str, tuple[Path, dict]] = {}
    for f in sorted(p.rglob("*.json")):
        try:
            data = json.loads(f.read_text())
        except (OSError, ValueError):
            continue  # not ours (or being written by someone else): only results count
        if not (isinstance(data, dict) and "status" in data and isinstance(data.get("photo"), str)):
            continue
        name = Path(data["photo"]).name
        if name in results:
            raise InputError(f"{f}: a second result for {name} in {p}")
        results[name] = (f, data)
    if not results:
        raise InputError(f"{p}: no result files (JSON written by correct --json or batch)")
    return results


def difference_stats(d) -> tuple[float | None, float | None, float | None, float | None]:
    """(min |d|, max |d|, mean d, sample std of d) of differences in degrees."""
    d = np.asarray(d, dtype=float)
    if d.size == 0:
        return None, None, None, None
    std = float(np.std(d, ddof=1)) if d.size > 1 else None
    return float(np.abs(d).min()), float(np.abs(d).max()), float(d.mean()), std


def _differences(angles: dict | None, ref) -> dict | None:
    if not angles:
        return None
    d = np.array([angles[a] for a in ANGLES]) - np.asarray(ref)
    d[0] = wrap_deg(d[0])
    return dict(zip(ANGLES, map(float, d)))


def evaluate(results_dir: str | os.PathLike, references: str | os.PathLike, statuses=("ok",),
             tolerance_deg: float = 0.1, results: dict[str, dict] | None = None) -> Evaluation:
    """Join a results folder with a reference CSV and compute Table 3 for the given statuses
    (``results``: the folder's results, when the caller has read them with :func:`load_results`)."""
    if results is None:
        results = load_results(results_dir)
    refs = read_references(references)
    photos = []
    for name, ref in refs.items():
        data = results.get(name)
        if data is None:
            continue
        photos.append({"photo": name, "status": data["status"], "reference": dict(zip(ANGLES, ref)),
                       "source": _differences(data.get("initial"), ref),
                       "corrected": _differences(data.get("corrected"), ref)})
    selected = [p for p in photos if p["status"] in statuses]
    counted = [p for p in selected if p["source"] and p["corrected"]]
    stats = tuple(AngleStats(a, kind, len(counted), *difference_stats([p[kind][a] for p in counted]))
                  for a in ANGLES for kind in KINDS)
    within = sum(1 for p in selected
                 if p["corrected"] and all(abs(v) <= tolerance_deg for v in p["corrected"].values()))
    return Evaluation(stats, tuple(photos), tuple(statuses), len(photos), within, tolerance_deg,
                      tuple(n for n in refs if n not in results), sum(1 for n in results if n not in refs),
                      len(selected))
