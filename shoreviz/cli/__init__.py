"""The ``shoreviz`` command line: thin wrappers over the library functions.

Typer is imported only in this package. Each command parses its arguments and calls one
library function; options shared by several commands are defined once in :mod:`.options`.
Commands live by subject: :mod:`.drone` (correct, view, check-shape, batch, reference,
evaluate), :mod:`.simulate` (simulate, demo) and :mod:`.cache` (cache info, cache clear).
Each command imports the library it needs when it runs: ``import shoreviz.cli`` (and
``shoreviz --help``) loads typer and rich only, no rerun, GDAL or OpenCV. User errors
(:class:`ShorevizError`) become one line on stderr and the error's exit code: 2 (bad input),
3, 5 (an output could not be written) or 6 (the output folder is in use by another run).
"""

from __future__ import annotations

import os
import sys

from rich.markup import escape

from ..errors import ShorevizError
from . import cache, drone, simulate  # noqa: F401  (the commands register on ``app``)
from .app import app, err_console

__all__ = ["app", "main"]


def main():
    """Console-script entry point: user errors become one line and exit code 2."""
    one_blas_thread()
    try:
        app()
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
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    sys.exit(code)
from . import export, positions, ship  # noqa: E402,F401
