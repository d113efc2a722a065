"""The ``shoreviz`` command line: thin wrappers over the library functions.

Typer is imported only in this package. Each command parses its arguments and calls one
library function; options shared by several commands are defined once in :mod:`.options`.
Commands live by subject: :mod:`.drone` (correct, view, check-shape, batch, reference,
evaluate), :mod:`.ship` (panorama, locate), :mod:`.simulate` (simulate, demo,
simulate-panorama), :mod:`.export` (export, ortho), :mod:`.positions` and :mod:`.cache`
(cache info, cache clear); :mod:`.base` holds the application and the helpers they share.
Each command imports the library it needs when it runs: ``import shoreviz.cli`` loads typer
and rich only, no rerun, GDAL or OpenCV, and not even the command modules: they register on
the application when it is first asked for (``shoreviz.cli.app``, or :func:`main` for any
command line but the top-level help). ``shoreviz --help`` is printed from :data:`COMMANDS`
alone. User errors (:class:`ShorevizError`) become one line on stderr and the error's exit
code: 2 (bad input), 3, 5 (an output could not be written) or 6 (the output folder is in use
by another run).
"""

from __future__ import annotations

import os
import sys

__all__ = ["COMMANDS", "app", "load_commands", "main"]

# The modules that define the commands, in the order they register (the order of the help).
MODULES = ("cache", "drone", "ship", "simulate", "export", "positions")

# The commands as ``shoreviz --help`` lists them: name, the module that defines it and the first
# paragraph of its help (the command's docstring, a command group's help). The top-level help is
# printed from these without importing the command modules, whose typer options cost more than
# typer itself, and a command line loads the module of its command only (all of them for a name
# that is none of these); tests/test_cli_startup.py checks them against what the modules register
# and the two help pages against each other.
COMMANDS: tuple[tuple[str, str, str], ...] = (
    ("correct", "drone", "Correct one photo's yaw, pitch and roll against a chart; record every iteration to Rerun."),
    ("view", "drone", "Open a recording in the Rerun viewer."),
    ("check-shape", "drone", "Before any photo exists: is the charted shoreline in view too straight to trust?"),
    ("batch", "drone", "Correct every photo of a flight against the best chart cell, with progress and resume."),
    ("reference", "drone", "Reference pitch and roll from ground control points (the paper's eq. 21-22)."),
    ("evaluate", "drone", "The paper's Table 3: differences of the source and corrected angles from reference angles."),
    ("panorama", "ship", "Render the chart as the ship's panoramic mirror camera sees it (seed Fig. 5b), and in Mercator "
                 "(5a)."),
    ("locate", "ship", "A ship's heading (and position) from one panoramic image matched to the chart; every iteration "
               "recorded."),
    ("simulate", "simulate", "Render a synthetic DJI photo of a chart with known true angles."),
    ("demo", "simulate", "Generate a harbour chart and a photo of it, correct the photo, print true vs corrected angles."),
    ("simulate-panorama", "simulate", "Render a synthetic panoramic mirror-camera image of a charted coast, with its truth."),
    ("export", "export", "Write corrected angles (or projection centres) for orthority, ODM or Metashape/Pix4D, in a map "
               "CRS."),
    ("ortho", "export", "Orthorectify a photo onto the water plane with the INS and the corrected angles, the chart line "
              "over both."),
    ("positions", "positions", "Projection centres from GNSS (+ lever arm) against the AT: DX/DY/DZ, Tables 2 and 3, time "
                  "offset, angles."),
)
GROUPS: tuple[tuple[str, str, str], ...] = (
    ("cache", "cache", "The parsed-chart cache: where it is, its size; clear it."),
)


def load_commands(modules: tuple[str, ...] = MODULES):
    """The application with the commands of ``modules`` registered (by default all; each module
    is imported once)."""
    import importlib

    for name in modules:
        importlib.import_module(f"{__name__}.{name}")
    from .base import app

    return app


def _modules_for(argv: list[str]) -> tuple[str, ...]:
    """The command modules a command line needs: its command's (the first word that is not an
    option: the group's options take no value), or all of them."""
    words = [a for a in argv if not a.startswith("-")]
    for name, module, _ in COMMANDS + GROUPS:
        if words and words[0] == name:
            return (module,)
    return MODULES


def __getattr__(name: str):
    if name == "app":
        return load_commands()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def help_app():
    """An application that lists :data:`COMMANDS` and :data:`GROUPS` as the real one does, each
    command without its options: enough for the top-level help, built without the command modules."""
    import typer

    from .base import ShorevizGroup, make_app

    out = make_app()
    for name, _, text in COMMANDS:
        def command() -> None:
            pass

        command.__doc__ = text
        out.command(name)(command)
    for name, _, text in GROUPS:
        out.add_typer(typer.Typer(cls=ShorevizGroup, no_args_is_help=True, help=text), name=name)
    return out


def main():
    """Console-script entry point: user errors become one line and exit code 2."""
    one_blas_thread()
    from ..errors import ShorevizError

    try:
        if sys.argv[1:] in ([], ["--help"]):  # the top-level help: the commands' names and help only
            help_app()()
        else:
            load_commands(_modules_for(sys.argv[1:]))()
    except ShorevizError as e:
        _fail_plain(str(e), e.exit_code)
    except KeyboardInterrupt:
        _fail_plain("interrupted", 130)


def one_blas_thread() -> None:
    """BLAS on one thread, unless the user chose otherwise; before numpy loads (this package
    does not import it). The matcher's products are small (a level's candidates by ten terms of
    a pixel model by ~700 points; 3 x 3 rotations by the chart points), where waking a BLAS
    thread pool costs more than it gains: on the shared 2-core machine a (500, 10) @ (10, 700)
    float32 product took 5.6 ms with OpenBLAS's threads and 0.17 ms on one, and search + trust
    of one photo 1.0 s against 0.18 s (docs/measurements.md). Batch workers inherit it: one
    process per core needs no thread pool within. The results are the same."""
    for var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def _fail_plain(message: str, code: int):
    from rich.markup import escape

    from .base import err_console

    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    sys.exit(code)
