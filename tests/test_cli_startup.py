"""The command line's start-up: what it imports, and its own coercion of plain option values
(shoreviz/cli/base.py) against typer's."""

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import typer.main
from typer._click.exceptions import BadParameter
from typer._coercion import build_runtime_param

from shoreviz import cli
from shoreviz.cli import app
from shoreviz.cli.base import _PlainValue, plain_coercion

ROOT = Path(__file__).resolve().parents[1]


def _loaded(argv: list[str], modules: tuple[str, ...]) -> list[str]:
    code = (f"import sys\nfrom shoreviz.cli import main\nsys.argv = ['shoreviz'] + {argv!r}\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            f"print('LOADED', ' '.join(m for m in {modules!r} if m in sys.modules))")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    loaded = [ln for ln in p.stdout.splitlines() if ln.startswith("LOADED")]
    assert loaded, p.stdout + p.stderr
    return loaded[-1].split()[1:]


def test_help_loads_no_pydantic_and_none_of_the_library():
    assert _loaded(["--help"], ("pydantic", "numpy", "rerun", "pyogrio", "cv2", "shoreviz.drone.params")) == []


def test_parsing_a_command_line_loads_no_pydantic(tmp_path):
    """Every option of ``correct`` given, in plain forms: typer's pydantic coercion is not needed
    (the command then stops on the missing photo, exit 2)."""
    argv = ["correct", str(tmp_path / "missing.jpg"), "--chart", str(tmp_path / "c.000"), "--shore-height", "0",
            "--geoid-height", "-22.5", "--water-level", "0.3", "--sigma-max", "3", "--keep-best", "4",
            "--radius-factor", "0.75", "--method", "robust", "--blur-sigma", "1e0", "--lat", "38.97",
            "--camera", str(tmp_path / "cam.json"), "--no-undistort", "--json", str(tmp_path / "o.json"),
            "--no-recording", "-q"]
    assert _loaded(argv, ("pydantic",)) == []
    assert _loaded(["--no-cache", "cache", "info"], ("pydantic",)) == []


def _param(command: str, name: str):
    group = typer.main.get_command(app)
    cmd = group.commands[command]
    return next(p for p in cmd.params if p.name == name)


def _outcome(coercer, value, param):
    try:
        out = coercer.coerce(value, param, None)
    except BadParameter as e:
        return ("error", e.message)
    return (type(out).__name__, out)


@pytest.mark.parametrize("command,name,values", [
    ("correct", "sigma_max", ["3", "-0.5", "1e-3", "2.50", "0", "-0", "12E+2", ".5", "5.", "inf", "-inf", "nan", "1_0",
                              " 1", "1 ", "abc", "", "1e400", "0x10", 3.0, 0, 7, True]),
    ("correct", "keep_best", ["4", "-3", "0", "007", "+3", "1.5", "1e3", "", "x", " 4", 5, 2.0, False]),
    ("correct", "method", ["robust", "", "é", " x "]),
    ("correct", "undistort", [True, False]),
    ("correct", "chart", ["a/b.000", "", ".", "setup.py", "-", Path("x/y")]),
    ("batch", "photos", [("a.jpg", "b"), (), ("",), ("tests",)]),
])
def test_plain_coercion_gives_what_typer_gives(command, name, values, monkeypatch):
    """Each value, coerced by shoreviz's plain coercion and by typer's own (pydantic) one: the
    same value of the same type, or the same error message; but a float that is not finite (nan,
    inf, 1e400), which typer takes, is refused."""
    monkeypatch.chdir(ROOT)
    param = _param(command, name)
    desc = param.type_descriptor
    kind = list if param.nargs == -1 else desc.annotation
    mine, theirs = _PlainValue(kind), build_runtime_param(desc)
    for v in values:
        a, b = _outcome(mine, v, param), _outcome(theirs, v, param)
        if b[0] == "float" and not math.isfinite(b[1]):
            assert a == ("error", f"{v!r} is not a finite number."), (v, a)
        else:
            assert a == b, (v, a, b)


def test_every_command_runs_with_the_plain_coercion_where_it_applies():
    """Each command's float, int, str and path options get the plain coercion, the others keep typer's."""
    group = typer.main.get_command(app)
    n = 0
    for cmd in group.commands.values():
        plain_coercion(cmd)
        for p in getattr(cmd, "params", ()):
            if isinstance(p._runtime_param, _PlainValue):
                n += 1
    assert n > 100


def test_the_help_list_is_the_commands_the_modules_register():
    """:data:`shoreviz.cli.COMMANDS` and :data:`~shoreviz.cli.GROUPS` (the top-level help's list)
    name every command and group the modules register, in their order, with the first paragraph
    of their help."""
    import inspect

    full = cli.load_commands()
    commands = [(c.name or c.callback.__name__.replace("_", "-"),
                 inspect.getdoc(c.callback).split("\n\n")[0]) for c in full.registered_commands]
    groups = [(g.name, g.typer_instance.info.help) for g in full.registered_groups]
    assert commands == [(name, text) for name, _, text in cli.COMMANDS]
    assert groups == [(name, text) for name, _, text in cli.GROUPS]


@pytest.mark.parametrize("name,module", [(n, m) for n, m, _ in cli.COMMANDS + cli.GROUPS])
def test_a_command_line_loads_its_commands_module(name, module):
    """The module :data:`shoreviz.cli.COMMANDS` names for a command registers it: ``shoreviz NAME
    --help`` with that module alone prints the command's own help."""
    code = (f"import sys\nfrom shoreviz import cli\nsys.argv = ['shoreviz', '--no-cache', {name!r}, '--help']\n"
            f"assert cli._modules_for(sys.argv[1:]) == ({module!r},)\n"
            "try:\n    cli.main()\nexcept SystemExit as e:\n    print('EXIT', e.code)\n"
            "print('MODULES', ' '.join(sorted(m for m in sys.modules if m.startswith('shoreviz.cli.'))))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="100"), timeout=120)
    assert "EXIT 0" in p.stdout and "Usage: " in p.stdout and f" {name} " in p.stdout, p.stdout + p.stderr
    assert f"shoreviz.cli.{module}" in p.stdout.splitlines()[-1].split()


@pytest.mark.parametrize("argv", [["--help"], []])
@pytest.mark.parametrize("width", ["80", "140"])
def test_the_top_level_help_is_the_full_applications(argv, width):
    """``shoreviz --help`` (and ``shoreviz`` alone) printed without the command modules: the same
    page and exit code as the application with every command loaded."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS=width)
    code = ("import sys\nfrom shoreviz import cli\nsys.argv = ['shoreviz'] + {!r}\n"
            "try:\n    {}()\nexcept SystemExit as e:\n    print('EXIT', e.code)\n"
            "print('COMMAND MODULES', any(m.startswith('shoreviz.cli.') and m != 'shoreviz.cli.base' "
            "for m in sys.modules))")
    fast = subprocess.run([sys.executable, "-c", code.format(argv, "cli.main")], capture_output=True, text=True,
                          env=env, timeout=120)
    full = subprocess.run([sys.executable, "-c", code.format(argv, "cli.load_commands()")], capture_output=True,
                          text=True, env=env, timeout=120)
    assert fast.stdout.splitlines()[-1] == "COMMAND MODULES False", fast.stdout + fast.stderr
    assert full.stdout.splitlines()[-1] == "COMMAND MODULES True"
    assert "correct" in fast.stdout + fast.stderr and "positions" in fast.stdout + fast.stderr
    assert (fast.stdout.splitlines()[:-1], fast.stderr) == (full.stdout.splitlines()[:-1], full.stderr)
