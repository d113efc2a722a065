"""The ``shoreviz`` command line: thin wrappers over the library functions.

Typer is imported only in this package. Each command parses its arguments and calls one
library function; options shared by several commands are defined once in :mod:`.options`.
Commands live by subject: :mod:`.drone` (correct, view, check-shape, batch, reference,
evaluate) and :mod:`.simulate` (simulate, demo). User errors (:class:`ShorevizError`) become
one line on stderr and exit code 2 (bad input) or 3.
"""

from __future__ import annotations

import json
import sys
from typing import NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from ..errors import InputError, ShorevizError
from ..io import atomic_write_text

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Correct a drone camera's yaw, pitch and roll by matching an ENC shoreline to the photo's edges.")

err_console = Console(stderr=True)


def fail(message: str, code: int = 2) -> NoReturn:
    """Print one error line and leave the command with ``code``."""
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def write_json(path: str, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` atomically, or to stdout for ``-``."""
    text = json.dumps(data, indent=2, allow_nan=False)
    if path == "-":
        sys.stdout.write(text + "\n")
        return
    atomic_write_text(path, text + "\n")


def console_for(json_out: str | None) -> Console:
    """The console for tables: stderr when the JSON goes to stdout."""
    return err_console if json_out == "-" else Console()


def main():
    """Console-script entry point: user errors become one line and exit code 2."""
    try:
        app()
    except ShorevizError as e:
        if isinstance(e, InputError):
            _fail_plain(str(e), 2)
        _fail_plain(str(e), 3)
    except KeyboardInterrupt:
        _fail_plain("interrupted", 130)


def _fail_plain(message: str, code: int):
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    sys.exit(code)





from . import drone, simulate  # noqa: E402,F401  (the commands register on ``app``)
