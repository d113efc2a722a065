"""The command line's defaults are the parameter dataclasses' defaults.

The CLI reads its options' defaults from the parameter dataclasses (``shoreviz.drone.params``,
``shoreviz.matcher.params``, ``shoreviz.ship.params``: plain dataclasses that import no numpy,
so ``shoreviz --help`` still loads typer and rich only). These tests bind every option that has a
dataclass counterpart to that field (the right field: the ship's ``--sigma-max`` is LocateParams',
not SearchParams'), check in the source that no such option restates its default as a literal,
and that the parameter modules stay free of numpy.
"""

from __future__ import annotations

import ast
import dataclasses
import subprocess
import sys
from pathlib import Path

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


# options whose class loads numpy (the mirror camera's geometry, the ship's IMU attitude): their
# defaults are written in shoreviz/cli/ship.py, and the first test binds them to those classes
LITERAL = {(c, name) for c in ("locate", "panorama")
           for name in ("mirror_image", "camera_below", "inner_px", "pitch", "roll")}
CLI = Path(__file__).resolve().parents[1] / "shoreviz" / "cli"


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


def _option_default(node: ast.expr) -> ast.expr | None:
    """The default expression of a parameter's default: ``typer.Option(D, ...)``'s D, or the default itself."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in ("Option", "Argument"):
        if node.args:
            return node.args[0]
        return next((k.value for k in node.keywords if k.arg == "default"), None)
    return node


def _literal(node: ast.expr | None) -> bool:
    """A literal value other than None (``3.0``, ``-1``, ``"robust"``, ``(1, 2)``)."""
    try:
        return node is not None and ast.literal_eval(node) is not None
    except ValueError:
        return False


def _restated_literals() -> list[str]:
    """(command, option) pairs of EXPECTED whose default is a literal other than None in the CLI's source
    (None is "not given", the library resolves it)."""
    found = []
    groups = {"CorrectionOptions": ("correct", "batch"), "OverrideOptions": ("correct", "batch")}
    for path in sorted(CLI.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            pairs: list[tuple[str, str, ast.expr | None]] = []
            if isinstance(node, ast.ClassDef) and node.name in groups:
                pairs = [(c, s.target.id, s.value) for s in node.body
                         if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name) for c in groups[node.name]]
            elif isinstance(node, ast.FunctionDef):
                names = [d.args[0].value if d.args and isinstance(d.args[0], ast.Constant)
                         else node.name.replace("_", "-") for d in node.decorator_list
                         if isinstance(d, ast.Call) and isinstance(d.func, ast.Attribute) and d.func.attr == "command"]
                a = node.args
                args = a.args + a.kwonlyargs
                defaults = [None] * (len(a.args) - len(a.defaults)) + a.defaults + a.kw_defaults
                pairs = [(c, a.arg, d) for c in names for a, d in zip(args, defaults)]
            for command, name, d in pairs:
                d = _option_default(d) if d is not None else None
                if name in EXPECTED.get(command, {}) and (command, name) not in LITERAL and _literal(d):
                    found.append(f"{path.name}: {command} --{name.replace('_', '-')} = {ast.unparse(d)}")
    return found


def test_no_option_restates_its_dataclass_default():
    restated = _restated_literals()
    assert not restated, "read these defaults from their dataclass: " + "; ".join(restated)


def test_the_restatement_check_finds_a_literal(monkeypatch, tmp_path):
    """The check above can fail: a copy of the CLI with one default written out is caught."""
    for p in CLI.glob("*.py"):
        (tmp_path / p.name).write_text(p.read_text())
    ship = tmp_path / "ship.py"
    text = ship.read_text()
    assert "typer.Option(LOCATE.search.sigma_max_deg," in text
    ship.write_text(text.replace("typer.Option(LOCATE.search.sigma_max_deg,", "typer.Option(10.0,"))
    options = tmp_path / "options.py"
    text = options.read_text()
    options.write_text(text.replace("keep_best: KeepBest = SearchParams.keep_best", "keep_best: KeepBest = 4"))
    monkeypatch.setattr(sys.modules[__name__], "CLI", tmp_path)
    assert sorted(_restated_literals()) == ["options.py: batch --keep-best = 4", "options.py: correct --keep-best = 4",
                                            "ship.py: locate --sigma-max = 10.0"]


def test_the_parameter_modules_import_no_numpy():
    code = ("import sys\nimport shoreviz.matcher.params, shoreviz.drone.params, shoreviz.ship.params\n"
            "from shoreviz.ship.params import LocateParams\nLocateParams()\n"
            "print(' '.join(m for m in ('numpy', 'cv2', 'shapely', 'pyproj', 'pyogrio', 'rerun') if m in sys.modules))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == []


def _commands(group, prefix=""):
    for name, cmd in group.commands.items():
        if hasattr(cmd, "commands"):  # a group (typer's own click: no isinstance against click's)
            yield from _commands(cmd, prefix + name + " ")
        else:
            yield prefix + name, cmd


def test_every_option_of_every_command_says_what_it_is():
    """`--help` explains each option: none is listed bare (locate's --pitch, --roll, --centre,
    --mirror-image ... were, while panorama's same options had their text)."""
    options = [(name, p) for name, cmd in _commands(get_command(app)) for p in cmd.params
               if p.param_type_name == "option"]
    assert len(options) > 200  # every command's, the cache group's subcommands too
    bare = [f"{name} {p.opts[0]}" for name, p in options if not (p.help or "").strip()]
    assert not bare, bare
