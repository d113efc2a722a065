"""Synthetic scenes with ground truth, for tests, benchmarks and the demo.

Nothing in the library's import graph imports this package: only the ``simulate`` and
``demo`` commands, the tests and the benchmarks do (as OpenSfM keeps ``synthetic_data``
apart from its pipeline).

- :mod:`.drone`: harbour scenes (from an S-57 cell or the built-in demo harbour), views,
  and the renderer of 20 MP DJI photos with INS-perturbed angles.
- :mod:`.demo`: the embedded default scenario of ``shoreviz demo``.
- :mod:`.xmp`: DJI XMP writing (the library only reads XMP).
"""

from .demo import DemoCase, demo_case, scene_for
from .drone import (
    DEMO_GEOID_HEIGHT_M,
    DEMO_ORIGIN,
    Pose,
    RenderParams,
    Scene,
    SimulatedPhoto,
    Structure,
    curved_shore_scene,
    demo_scene,
    pick_views,
    quay_harbour_scene,
    render,
    scene_from_chart,
    simulate_chart_views,
    simulate_flight_photo,
    simulate_photo,
    straight_scene,
    structures_in_view,
    two_sided_lines,
    write_geojson,
    write_photo,
)
from .xmp import insert_xmp

__all__ = [
    "DEMO_GEOID_HEIGHT_M", "DEMO_ORIGIN", "DemoCase", "demo_case", "scene_for", "Pose", "RenderParams", "Scene",
    "SimulatedPhoto", "Structure", "curved_shore_scene", "quay_harbour_scene",
    "demo_scene", "insert_xmp", "pick_views", "render", "scene_from_chart", "simulate_chart_views",
    "simulate_flight_photo", "simulate_photo", "straight_scene", "structures_in_view", "two_sided_lines",
    "write_geojson", "write_photo",
]
