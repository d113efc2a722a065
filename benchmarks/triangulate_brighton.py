"""A real aerial triangulation of the shared 14-photo Brighton Beach flight, against its GNSS.

    python benchmarks/triangulate_brighton.py [--out /tmp/brighton_at] [--width 1000] [--reuse]

1. The photos are resized (``--width`` px, INTER_AREA) into a temporary folder (never into the
   repository), one camera (SIMPLE_RADIAL, focal from the FC300S's 3.61 mm / 6.17 mm sensor
   width, refined by the bundle adjustment).
2. pycolmap (``pip install 'shoreviz[at]'``), CPU only: SIFT features, exhaustive matching,
   incremental mapping.
3. The model is georegistered to the photos' GNSS (XMP/EXIF latitude, longitude, AbsoluteAltitude)
   by a least-squares similarity (Umeyama) in ECEF: there are no ground control points.
4. The georegistered model is written (COLMAP text, ECEF coordinates) to ``OUT/model``;
   :func:`shoreviz.positions.compare.compare_positions` runs on it (as ``shoreviz positions ... --at
   OUT/model --format colmap --at-crs EPSG:4978`` would) and Table 2, Table 3, the time offset
   and the gimbal angles against the AT angles are printed.

What the georegistration means: a similarity fitted to the GNSS centres absorbs the mean
offset (DX, DY, DZ means are ~0 by construction), a common rotation and a scale, i.e. any
difference that is a similarity of the block. What remains in DX/DY/DZ is the GNSS noise and
whatever part of the GNSS error (and of the model's own distortion) is not a similarity.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

PHOTOS = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "photos" / "brighton_beach"
if not PHOTOS.is_dir():
    PHOTOS = Path("/work/shared/data/photos/brighton_beach")

FOCAL_MM, SENSOR_WIDTH_MM = 3.61, 6.17  # DJI FC300S (Phantom 3 Pro), 1/2.3" sensor


def resize_photos(src: list[Path], dst: Path, width: int) -> tuple[int, int]:
    """Write each photo resized to ``width`` px into ``dst``; returns the (width, height) used."""
    dst.mkdir(parents=True, exist_ok=True)
    size = (0, 0)
    for p in src:
        img = cv2.imread(str(p), cv2.IMREAD_COLOR)
        h = round(img.shape[0] * width / img.shape[1])
        small = cv2.resize(img, (width, h), interpolation=cv2.INTER_AREA)
        cv2.imwrite(str(dst / p.name), small, [cv2.IMWRITE_JPEG_QUALITY, 95])
        size = (width, h)
    return size


def triangulate(images: Path, work: Path, size: tuple[int, int], full_width: int,
                refine_principal_point: bool = False) -> tuple[object, dict]:
    """SIFT + exhaustive matching + incremental mapping; returns (largest reconstruction, timings)."""
    import pycolmap

    db = work / "database.db"
    db.unlink(missing_ok=True)
    f = FOCAL_MM / SENSOR_WIDTH_MM * full_width * size[0] / full_width
    reader = pycolmap.ImageReaderOptions()
    reader.camera_model = "SIMPLE_RADIAL"
    reader.camera_params = f"{f},{size[0] / 2},{size[1] / 2},0"
    extraction = pycolmap.FeatureExtractionOptions()
    extraction.use_gpu = False
    extraction.num_threads = 2
    extraction.sift.max_num_features = 8192
    t: dict[str, float] = {}
    t0 = time.perf_counter()
    pycolmap.extract_features(db, images, camera_mode=pycolmap.CameraMode.SINGLE, reader_options=reader,
                              extraction_options=extraction, device=pycolmap.Device.cpu)
    t["features_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    matching = pycolmap.FeatureMatchingOptions()
    matching.use_gpu = False
    matching.num_threads = 2
    pycolmap.match_exhaustive(db, matching_options=matching, device=pycolmap.Device.cpu)
    t["matching_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    opts = pycolmap.IncrementalPipelineOptions()
    opts.num_threads = 2
    opts.random_seed = 1
    opts.ba_refine_principal_point = refine_principal_point
    sparse = work / "sparse"
    sparse.mkdir(exist_ok=True)
    recs = pycolmap.incremental_mapping(db, images, sparse, options=opts)
    t["mapping_s"] = time.perf_counter() - t0
    if not recs:
        raise SystemExit("incremental mapping reconstructed nothing")
    best = max(recs.values(), key=lambda r: r.num_reg_images())
    return best, t


def umeyama(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Least-squares similarity dst ~ s R src + t (Umeyama 1991): returns (s, R, t)."""
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    u, sig, vt = np.linalg.svd(cov)
    e = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        e[2, 2] = -1.0
    r = u @ e @ vt
    s = float(np.trace(np.diag(sig) @ e) / (a * a).sum(axis=1).mean())
    return s, r, mu_d - s * r @ mu_s


def georegister(rec, gnss_ecef: dict[str, np.ndarray]) -> tuple[float, np.ndarray, np.ndarray, dict[str, float]]:
    """Transform ``rec`` in place onto the GNSS centres (ECEF) by a similarity; returns it and its residuals."""
    import pycolmap

    names = [im.name for im in rec.images.values() if im.has_pose and im.name in gnss_ecef]
    src = np.array([rec.find_image_with_name(n).projection_center() for n in names])
    dst = np.array([gnss_ecef[n] for n in names])
    # centre the target first: ECEF coordinates are ~6e6 m and the SVD works on the spread
    origin = dst.mean(axis=0)
    s, r, t = umeyama(src, dst - origin)
    check = pycolmap.estimate_sim3d(src, dst - origin)  # pycolmap's own estimate, as a cross-check
    if check is not None:
        m = np.asarray(check.matrix())
        if not np.allclose(m[:, :3], s * r, atol=1e-6 * s) or not np.allclose(m[:, 3], t, atol=1e-4):
            print("warning: pycolmap.estimate_sim3d disagrees with the numpy Umeyama fit", file=sys.stderr)
    rec.transform(pycolmap.Sim3d(s, pycolmap.Rotation3d(r), t + origin))
    res = {n: float(np.linalg.norm(rec.find_image_with_name(n).projection_center() - gnss_ecef[n])) for n in names}
    return s, r, t + origin, res


def leave_one_out(raw_centres: dict[str, np.ndarray], gnss_ecef: dict[str, np.ndarray]) -> np.ndarray:
    """GNSS - AT in ENU (n, 3), each photo's AT centre from a similarity fitted to the *other* photos' GNSS."""
    from shoreviz.geo.frames import geodetic_from_ecef
    from shoreviz.positions.exterior import enu_from_ecef

    names = sorted(n for n in raw_centres if n in gnss_ecef)
    src = np.array([raw_centres[n] for n in names])
    dst = np.array([gnss_ecef[n] for n in names])
    origin = dst.mean(axis=0)
    lat, lon, _ = geodetic_from_ecef(origin.reshape(1, 3))
    enu = enu_from_ecef(float(np.ravel(lat)[0]), float(np.ravel(lon)[0]))
    out = []
    for i in range(len(names)):
        keep = np.arange(len(names)) != i
        s, r, t = umeyama(src[keep], dst[keep] - origin)
        out.append(enu @ (dst[i] - origin - (s * r @ src[i] + t)))
    return np.array(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "brighton_at")
    ap.add_argument("--width", type=int, default=1000, help="resize the photos to this width (px)")
    ap.add_argument("--photos", type=Path, default=PHOTOS)
    ap.add_argument("--reuse", action="store_true", help="reuse OUT/raw (skip the triangulation)")
    ap.add_argument("--refine-principal-point", action="store_true",
                    help="let the bundle adjustment move the principal point (COLMAP keeps it fixed by default)")
    args = ap.parse_args()

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from shoreviz.positions.compare import WGS84_3D, compare_positions, read_gnss_positions
    from shoreviz.positions.exterior import ECEF, ecef_from_crs, read_exterior

    photos = sorted(args.photos.glob("*.JPG"))
    if not photos:
        raise SystemExit(f"no photos in {args.photos}")
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    import pycolmap

    timings: dict[str, float] = {}
    if args.reuse and (out / "raw" / "images.bin").exists():
        rec = pycolmap.Reconstruction(str(out / "raw"))
    else:
        with tempfile.TemporaryDirectory(prefix="brighton_at_") as tmp:
            t0 = time.perf_counter()
            full_w = cv2.imread(str(photos[0]), cv2.IMREAD_REDUCED_GRAYSCALE_8).shape[1] * 8
            size = resize_photos(photos, Path(tmp) / "images", args.width)
            timings["resize_s"] = time.perf_counter() - t0
            rec, t = triangulate(Path(tmp) / "images", Path(tmp), size, full_w, args.refine_principal_point)
            timings.update(t)
            timings["triangulation_total_s"] = time.perf_counter() - t0
        (out / "raw").mkdir(exist_ok=True)
        rec.write_binary(str(out / "raw"))
    raw_centres = {im.name: np.asarray(im.projection_center()) for im in rec.images.values() if im.has_pose}
    gnss = read_gnss_positions(photos)
    gnss_ecef = {g.photo: ecef_from_crs(WGS84_3D, [[g.lon_deg, g.lat_deg, g.h_m]])[0] for g in gnss}
    s, r, t, res = georegister(rec, gnss_ecef)
    model_dir = out / "model"
    if model_dir.exists():
        shutil.rmtree(model_dir)
    model_dir.mkdir()
    rec.write_text(str(model_dir))
    t0 = time.perf_counter()
    model = read_exterior(model_dir, "colmap", ECEF.to_string())
    result = compare_positions(photos, model)
    timings["positions_s"] = time.perf_counter() - t0
    (out / "positions.json").write_text(json.dumps(result.as_dict(), indent=2))
    (out / "positions.csv").write_text(result.positions_csv())

    print(f"photos: {len(photos)}; registered {rec.num_reg_images()}; 3-D points {rec.num_points3D()}; "
          f"mean reprojection error {rec.compute_mean_reprojection_error():.3f} px at {args.width} px width; "
          f"camera {next(iter(rec.cameras.values())).params_to_string()} (f, cx, cy, k at {args.width} px)")
    angle = math.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
    print(f"similarity: scale {s:.5f}, rotation {angle:.3f} deg; "
          f"residual |GNSS - AT| mean {np.mean(list(res.values())):.3f} m, max {max(res.values()):.3f} m")
    print("timings (s): " + ", ".join(f"{k} {v:.1f}" for k, v in timings.items()))
    print(f"\nTable 2 ({result.crs_name}, {len(result.photos)} photos), metres")
    print(f"{'':10s}" + "".join(f"{a:>10s}" for a in ("DX", "DY", "DZ")))
    for key in ("mean_m", "std_m", "min_m", "max_m", "median_m"):
        print(f"{key:10s}" + "".join(f"{getattr(st, key):10.3f}" for st in result.table2))
    for fits in (result.table3_epoch, result.table3_time):
        if fits is None:
            continue
        print(f"\nTable 3 (against {fits[0].against}{' index' if fits[0].against == 'epoch' else ', s'})")
        print(f"{'':12s}" + "".join(f"{a:>12s}" for a in ("DX", "DY", "DZ")))
        print(f"{'slope':12s}" + "".join(f"{f.slope_m_per_unit:12.3e}" for f in fits))
        print(f"{'intercept_m':12s}" + "".join(f"{f.intercept_m:12.3f}" for f in fits))
        print(f"{'fit_rms_m':12s}" + "".join(f"{f.fit_rms_m:12.3f}" for f in fits))
    if result.time_offset is not None:
        to = result.time_offset
        print(f"\ncamera-GNSS time offset: {to.offset_ms:.0f} +- {to.std_ms:.0f} ms ({to.velocity_source}, "
              f"{to.n} photos)")
    print("\ngimbal minus AT angles (paper convention), deg")
    for a in result.angles:
        print(f"  {a.angle:10s} mean {a.mean_deg:+.3f}  std {a.std_deg:.3f}  "
              f"min {a.min_deg:+.3f}  max {a.max_deg:+.3f}")
    for w in result.warnings:
        print("warning:", w)
    loo = leave_one_out(raw_centres, gnss_ecef)
    print("\nleave-one-out (each photo's GNSS left out of the similarity fit), ENU metres")
    print(f"{'':10s}" + "".join(f"{a:>10s}" for a in ("dE", "dN", "dU")))
    print(f"{'mean':10s}" + "".join(f"{v:10.3f}" for v in loo.mean(axis=0)))
    print(f"{'std':10s}" + "".join(f"{v:10.3f}" for v in loo.std(axis=0, ddof=1)))
    print(f"{'max abs':10s}" + "".join(f"{v:10.3f}" for v in np.abs(loo).max(axis=0)))
    print(f"\nmodel: {model_dir}\nthe same through the CLI:\n  python -m shoreviz positions {args.photos}/*.JPG "
          f"--at {model_dir} --format colmap --at-crs EPSG:4978 --out {out / 'positions'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
