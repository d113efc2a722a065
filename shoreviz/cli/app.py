"""The Typer application and the helpers every command uses (one-line errors, JSON output)."""

from __future__ import annotations

import json
import sys
from typing import NoReturn

import typer
from rich.console import Console
from rich.markup import escape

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
