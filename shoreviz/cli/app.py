"""The Typer application and the helpers every command uses (one-line errors, JSON output)."""

from __future__ import annotations

import importlib
import os
import sys
import types
from typing import Annotated, NoReturn


class _Deferred(types.ModuleType):
    """A stand-in for a rich module that typer's help renderer imports but shoreviz never uses.

    ``typer.rich_utils`` (every ``--help`` and every option error) imports ``rich.markdown``
    (markdown-it, pygments) and ``rich.traceback`` at its top: they serve ``rich_markup_mode=
    "markdown"`` and pretty tracebacks, both off here, and cost more than typer itself. The
    stand-in hands out placeholders; the first real use of one (a call, or any other name)
    imports the real module, which then replaces the stand-in.
    """

    def __init__(self, name: str, names: tuple[str, ...]):
        super().__init__(name)
        self._names = names

    def _real(self) -> types.ModuleType:
        if sys.modules.get(self.__name__) is self:
            del sys.modules[self.__name__]
        return importlib.import_module(self.__name__)

    def __getattr__(self, attr: str):
        if attr.startswith("__"):  # the import system asking (__path__, ...): a plain module has none
            raise AttributeError(attr)
        if attr not in self._names:
            return getattr(self._real(), attr)
        module = self

        class Placeholder:
            def __new__(cls, *args, **kwargs):  # the first use: the real thing
                return getattr(module._real(), attr)(*args, **kwargs)

        Placeholder.__name__ = Placeholder.__qualname__ = attr
        return Placeholder


for _name, _names in (("rich.markdown", ("Markdown",)), ("rich.traceback", ("Traceback",))):
    if _name not in sys.modules and "typer.rich_utils" not in sys.modules:
        sys.modules[_name] = _Deferred(_name, _names)

import typer  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.markup import escape  # noqa: E402

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Correct a drone camera's yaw, pitch and roll by matching an ENC shoreline to the photo's edges.")

err_console = Console(stderr=True)


@app.callback()
def _global_options(
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Parse the charts again instead of reading the parsed-chart cache (shoreviz cache info), and write no cache entry.")] = False,
) -> None:
    if no_cache:  # in the environment, so that batch's worker processes inherit it
        os.environ["SHOREVIZ_NO_CACHE"] = "1"


def fail(message: str, code: int = 2) -> NoReturn:
    """Print one error line and leave the command with ``code``."""
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def write_json(path: str, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` atomically, or to stdout for ``-``."""
    import json  # on use: --help and option errors do without it

    text = json.dumps(data, indent=2, allow_nan=False)
    if path == "-":
        sys.stdout.write(text + "\n")
        return
    from ..io import atomic_write_text  # (with its locks and sockets) when a file is written

    atomic_write_text(path, text + "\n")


def console_for(json_out: str | None) -> Console:
    """The console for tables: stderr when the JSON goes to stdout."""
    return err_console if json_out == "-" else Console()
