"""The embedded default scenario of ``shoreviz demo``: a generated harbour and one photo of it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .drone import (
    DEMO_GEOID_HEIGHT_M,
    DEMO_ORIGIN,
    Pose,
    Scene,
    demo_scene,
    scene_from_chart,
    simulate_photo,
    write_geojson,
)


@dataclass(frozen=True)
class DemoCase:
    """The demo's chart and photo on disk, the photo's true pose, and the INS errors in its XMP."""

    chart_path: Path
    photo_path: Path
    truth: Pose
    ins_error_deg: tuple[float, float, float]
    geoid_height_m: float = DEMO_GEOID_HEIGHT_M


def demo_case(folder: str | Path, seed: int = 7) -> DemoCase:
    """Write the demo harbour chart (GeoJSON) and a 20 MP photo of it with INS-perturbed angles."""
    folder = Path(folder)
    rng = np.random.default_rng(seed)
    scene, chart = demo_scene()
    chart_path = folder / "demo_harbour.geojson"
    write_geojson(chart_path, chart)
    truth = Pose(DEMO_ORIGIN[0], DEMO_ORIGIN[1], DEMO_GEOID_HEIGHT_M + 100.0,
                 float(rng.uniform(0, 360)), float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3)))
    err = (float(rng.uniform(-2, 2)), float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)))
    photo = folder / "demo_photo.jpg"
    simulate_photo(photo, scene, truth, err, seed=seed)
    return DemoCase(chart_path, photo, truth, err)


def scene_for(chart: str | Path | None, lat_deg: float | None, lon_deg: float | None,
              shore_height_m: float | None) -> tuple[Scene, float, float, float]:
    """The scene ``shoreviz simulate`` renders: the demo harbour, or an S-57 cell around (lat, lon).

    Returns (scene, lat, lon, shore height); ValueError when a chart is given without a position,
    ChartError when the chart has no land and no structure around it (off the chart, open water).
    """
    if chart is None:
        lat = DEMO_ORIGIN[0] if lat_deg is None else lat_deg
        lon = DEMO_ORIGIN[1] if lon_deg is None else lon_deg
        sh = DEMO_GEOID_HEIGHT_M if shore_height_m is None else shore_height_m
        return demo_scene(shore_height_m=sh)[0], lat, lon, sh
    if lat_deg is None or lon_deg is None:
        raise ValueError("--lat and --lon are required with --chart")
    sh = 0.0 if shore_height_m is None else shore_height_m
    d = 0.02
    scene = scene_from_chart(chart, (lon_deg - d, lat_deg - d, lon_deg + d, lat_deg + d), sh)
    if not scene.land and not scene.structures:  # nothing to render the shore of (the renderer needs some)
        from ..errors import ChartError
        from ..sources.chart import chart_bounds

        x0, y0, x1, y1 = chart_bounds(chart)
        where = ("outside the chart, which covers" if not (x0 <= lon_deg <= x1 and y0 <= lat_deg <= y1)
                 else "over open water in the chart, which covers")
        raise ChartError(f"{chart}: no charted land or structure within {d:g} deg of --lat {lat_deg:g} --lon "
                         f"{lon_deg:g} ({where} lat {y0:.4f}..{y1:.4f}, lon {x0:.4f}..{x1:.4f})")
    return scene, lat_deg, lon_deg, sh
