"""Diagnose a failed photo: a view along a straight quay (the paper's photo 5), and the next photo with a bend.

    python examples/diagnose_straight_pier.py [--out recordings]

A straight quay face, charted every 10 m with 15 cm of digitising noise, turns a right-angle
corner. A drone flies along it. Two photos of that flight are simulated with the same INS
errors and corrected with recordings:

- photo A sees only the straight face. The shape check flags it *before* matching
  (`straight_shoreline`); after matching, observability names the combination of angles the
  photo cannot determine, and the status is `degenerate`: the chart line lies on the quay
  face, but the photo barely tells where along it;
- photo B, the same flight 310 m further on, has the corner in view: the shape check passes,
  every angle is determined, the status is `ok` and the reported standard deviations are small.

It prints both diagnoses and what to look at in the two recordings.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np
import shapely
from _common import RECORDINGS
from shapely.geometry import LineString, Polygon

from shoreviz.drone.pipeline import CorrectParams, correct
from shoreviz.drone.view import footprint_enu
from shoreviz.geo.frames import LocalFrame, wrap_deg
from shoreviz.recording import Recorder
from shoreviz.synthetic import Pose, Scene, simulate_photo, write_geojson

LAT, LON = 47.27, -122.42  # a made-up quay on open water
AZIMUTH_DEG = 35.0  # direction of the quay face from north
INS_ERROR = (1.5, -0.8, 0.6)  # yaw, pitch, roll (deg) added to the true angles in both photos


def bent_quay(seed: int = 1, half_length_m: float = 600.0, step_m: float = 10.0, jitter_m: float = 0.15,
              scene_jitter_m: float = 0.05):
    """A straight quay face along AZIMUTH_DEG that ends at a right-angle corner at the origin
    (land on the left); the scene and its chart (the face and the corner side, digitised
    with ``jitter_m`` of perpendicular noise). The quay as built differs from its charted line
    by ``scene_jitter_m`` of noise of its own, as a real one does: drawn from the very line the
    chart holds, its digitising wiggles would pin the slide along it, which no real quay does."""
    rng = np.random.default_rng(seed)
    frame = LocalFrame(LAT, LON, 0.0)
    a = math.radians(AZIMUTH_DEG)
    t = np.array([math.sin(a), math.cos(a)])  # along the face (E, N)
    n = np.array([t[1], -t[0]])  # to its right: the water side
    s = np.arange(-half_length_m, step_m / 2, step_m)
    face = s[:, None] * t + rng.normal(0, jitter_m, len(s))[:, None] * n
    side = face[-1] + s[::-1, None] * n + rng.normal(0, jitter_m, len(s))[:, None] * t  # the corner, into the land
    shore = np.vstack([face, side[1:]])

    def lonlat(xy):
        lat, lon, _ = frame.geodetic_from_enu(np.column_stack([xy, np.zeros(len(xy))]))
        return np.column_stack([lon, lat])

    srng = np.random.default_rng(seed + 1000)
    built = np.vstack([face + srng.normal(0, scene_jitter_m, len(face))[:, None] * n,
                       side[1:] + srng.normal(0, scene_jitter_m, len(side) - 1)[:, None] * t])
    land = Polygon(lonlat(np.vstack([built, [face[0] - half_length_m * n]])))
    chart = [(LineString(lonlat(shore)), {"kind": "quay"})]
    return Scene(land=(land,), shore_height_m=0.0, name="bent quay"), chart, t, n


def slide_m(result, truth: Pose, t, n) -> tuple[float, float]:
    """How far the corrected angles move the photo's footprint from where it truly lies:
    (along the quay, across it), metres."""
    cam, dz = result.setup.camera, -truth.alt_m
    c_true = shapely.Polygon(footprint_enu(cam, truth.angles(), dz)).centroid
    c_corr = shapely.Polygon(footprint_enu(cam, result.corrected_deg, dz)).centroid
    d = np.array([c_corr.x - c_true.x, c_corr.y - c_true.y])
    return float(d @ t), float(d @ n)


def report(name: str, result, truth: Pose, t, n, path: Path) -> None:
    sh = result.setup.shape
    obs = result.observability
    err = np.array(result.corrected_deg) - np.array(truth.angles())
    err[0] = wrap_deg(err[0])
    along, across = slide_m(result, truth, t, n)
    print(f"\n{name}: status {result.status}  (recording {path})")
    print(f"  shape check: direction spread {sh.direction_spread:.4f}, {sh.n_bends} bends, "
          f"{'STRAIGHT' if sh.straight else 'not straight'}")
    for w in result.warnings:
        print(f"  [{w.code}] {w.message}")
    if obs is not None:
        print(f"  observability: eigenvalue ratio {obs.eigen_ratio:.1e}; weakest direction {obs.weakest_words}; "
              f"std yaw {obs.std_deg[0]:.3g}, pitch {obs.std_deg[1]:.3g}, roll {obs.std_deg[2]:.3g} deg")
    print(f"  error of the corrected angles: yaw {err[0]:+.4f}, pitch {err[1]:+.4f}, roll {err[2]:+.4f} deg; the "
          f"footprint lies {along:+.2f} m along the quay and {across:+.2f} m across it from the truth")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=RECORDINGS, help="folder for the two recordings")
    args = ap.parse_args()
    scene, chart_lines, t, n = bent_quay()
    frame = LocalFrame(LAT, LON, 0.0)
    yaw = AZIMUTH_DEG + 85.0  # image-up almost square to the quay: the face runs across the photo
    rec_paths = {"A": args.out / "diagnose_straight_pier.rrd", "B": args.out / "diagnose_straight_pier_bend.rrd"}
    with tempfile.TemporaryDirectory(prefix="shoreviz-example-") as tmp:
        chart = Path(tmp) / "bent_quay.geojson"
        write_geojson(chart, chart_lines)
        for name, s_m, label in (("A", -350.0, "photo A, straight face only"),
                                 ("B", -40.0, "photo B, the corner in view")):
            # the drone flies along the quay, 8 m over the water side of the face
            east, north = s_m * t + 8.0 * n
            lat, lon, _ = frame.geodetic_from_enu(np.array([[east, north, 0.0]]))
            truth = Pose(float(lat[0]), float(lon[0]), 100.0, yaw, 2.0, -1.0)
            photo = simulate_photo(Path(tmp) / f"quay_{name}.jpg", scene, truth, INS_ERROR, seed=2)
            result = correct(photo.path, chart, CorrectParams(shore_height_m=0.0),
                             observers=[Recorder(rec_paths[name])])
            report(label, result, truth, t, n, rec_paths[name])
    print(f"""
what to look at (shoreviz view {rec_paths['A']}, then {rec_paths['B']}):
- A, `parameters` and `log`: the shape check's verdict (direction spread, bends, STRAIGHT) and the
  warnings `straight_shoreline` (before matching) and `weakly_observable` (after), with the weak
  combination in words; photo/shape/simplified is the white RDP-simplified line: one segment;
- A, the photo: the cyan answer (photo/enc/refined) lies on the quay face; sliding it along the
  face (the weak combination) changes almost nothing the photo can see - only the clutter along
  the quay (boats, sheds) holds it, so A's error in that combination is several times B's (above);
- A, `std/*`: the standard deviation of the weak combination's main angle is several times the
  others'; `shape/*`: the shape measures;
- B, the same views: the corner bends the simplified line, the log says status ok, and the
  std/* of every angle is small: this photo, and not A, is the one to trust.""")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
