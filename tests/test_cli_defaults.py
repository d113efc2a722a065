"""The command line's defaults are the parameter dataclasses' defaults.

The CLI declares its options' defaults as literals (``shoreviz --help`` shows them, and the
command modules import the library lazily, when a command runs); this test binds every
option that has a dataclass counterpart to that field, so a default changed in one place
and not the other fails here.
"""

from __future__ import annotations

import dataclasses

import pytest
from typer.main import get_command

from shoreviz.cameras.mirror import MirrorCamera
from shoreviz.cli import app
from shoreviz.cli import options as o
from shoreviz.drone.batch import BatchOptions
from shoreviz.drone.params import CorrectParams
from shoreviz.drone.resolve import Overrides
from shoreviz.ship.locate import LocateParams
from shoreviz.ship.state import ShipState

P = CorrectParams()
L = LocateParams()


def _field_default(cls, name):
    f = {f.name: f for f in dataclasses.fields(cls)}[name]
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]


OV = Overrides()
OVERRIDES = {"lat": OV.lat_deg, "lon": OV.lon_deg, "alt": OV.alt_m, "yaw": OV.yaw_deg, "pitch": OV.pitch_deg,
             "roll": OV.roll_deg, "camera": OV.camera_file, "poses": OV.poses_file, "height_datum": OV.height_datum}
CORRECTION = {
    "shore_height": P.shore_height_m, "geoid_height": P.geoid_height_m, "water_level": P.water_level_m,
    "features": P.features, "method": P.search.method, "sigma_max": P.search.sigma_max_deg,
    "radius_factor": P.search.radius_factor, "keep_best": P.search.keep_best, "structures": P.structures,
    "nominal_widths": not P.widths.estimate, "frame": P.frame, "blur_sigma": P.edges.blur_sigma_px,
    "canny_low": P.edges.canny_low, "canny_high": P.edges.canny_high, "sobel_aperture": P.edges.sobel_aperture,
    "undistort": P.edges.undistort, "no_refine": not P.refine.enabled, "tolerance": P.trust.tolerance_deg,
    "refraction": P.horizon.refraction_k, "edges": P.edges.source,
}
MIRROR = {"mirror_image": _field_default(MirrorCamera, "mirror_image"),
          "camera_below": _field_default(MirrorCamera, "camera_below"),
          "rim_px": _field_default(MirrorCamera, "rim_px"), "inner_px": _field_default(MirrorCamera, "inner_px"),
          "pitch": _field_default(ShipState, "pitch_deg"), "roll": _field_default(ShipState, "roll_deg"),
          "shore_height": L.panorama.shore_height_m, "geoid_height": L.panorama.geoid_height_m,
          "water_level": L.panorama.water_level_m, "refraction": L.panorama.refraction_k}

EXPECTED = {
    "correct": CORRECTION | OVERRIDES,
    "batch": CORRECTION | OVERRIDES | {"jobs": _field_default(BatchOptions, "jobs"),
                           "executor": _field_default(BatchOptions, "executor"),
                           "scheduler": _field_default(BatchOptions, "scheduler"),
                           "wait": _field_default(BatchOptions, "wait")},
    "check-shape": {k: CORRECTION[k] for k in ("shore_height", "geoid_height", "water_level", "features",
                                                "structures")},
    "locate": MIRROR | {"solve": L.solve, "sigma_max": L.search.sigma_max_deg, "canny_low": L.edges.canny_low,
                        "canny_high": L.edges.canny_high, "features": L.panorama.features},
    "panorama": MIRROR | {"features": L.panorama.features, "marks": _field_default(type(L.panorama), "marks")},
}


def _defaults(command: str) -> dict[str, object]:
    cmd = get_command(app).commands[command]  # type: ignore[attr-defined]
    return {p.name: p.default for p in cmd.params}


@pytest.mark.parametrize("command", sorted(EXPECTED))
def test_cli_defaults_are_the_dataclass_defaults(command):
    got = _defaults(command)
    missing = sorted(set(EXPECTED[command]) - set(got))
    assert not missing, f"{command}: no option {missing}"
    wrong = {k: (got[k], v) for k, v in EXPECTED[command].items() if got[k] != v}
    assert not wrong, f"{command}: option default != dataclass default: {wrong}"



def test_an_option_group_arrives_as_its_dataclass():
    import typer
    from typer.testing import CliRunner

    got = {}
    toy = typer.Typer()

    @toy.command()
    @o.grouped
    def run(photo: str, correction: o.CorrectionOptions, metadata: o.OverrideOptions, quiet: bool = False):
        got.update(photo=photo, correction=correction, metadata=metadata, quiet=quiet)

    r = CliRunner().invoke(toy, ["p.jpg", "--sigma-max", "1.5", "--no-refine", "--yaw", "12", "--quiet"])
    assert r.exit_code == 0, r.output
    assert got["photo"] == "p.jpg" and got["quiet"] is True
    assert got["correction"] == o.CorrectionOptions(sigma_max=1.5, no_refine=True)
    assert got["metadata"] == o.OverrideOptions(yaw=12.0)
    p = o.CorrectionOptions(shore_height=2.0, sigma_max=1.5, no_refine=True).params(keep_image=False)
    assert p.search.sigma_max_deg == 1.5 and not p.refine.enabled and p.shore_height_m == 2.0
