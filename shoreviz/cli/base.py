"""The Typer application and the helpers every command uses (one-line errors, JSON output, the
plain coercion of option values)."""

from __future__ import annotations

import importlib
import math
import os
import re
import sys
import types
from pathlib import Path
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
from typer.core import TyperGroup  # noqa: E402

_FLOAT = re.compile(r"-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][-+]?[0-9]+)?")
_INT = re.compile(r"-?(0|[1-9][0-9]*)")
_NOT_MINE = object()


class _PlainValue:
    """The coercion of one option or argument of a plain type (float, int, str, a path without
    checks), in place of typer's.

    Typer coerces every value through a pydantic ``TypeAdapter`` it builds per parameter when
    the command runs: importing pydantic and building the adapters of ``correct``'s options
    cost 0.17 s of CPU (0.52 s against 0.35 s for a ``correct`` that stops at its missing
    photo, docs/measurements.md), half of the command's start-up. A value in a plain form (``12``,
    ``-0.5``, ``1e-3``, a file name) is converted here as pydantic converts it; anything else
    (``.5``, ``inf``, ``abc``) goes to typer's own coercion, built on first need, so that its
    result or its error message is typer's (tests/test_cli_startup.py compares the two). A float
    that is not finite (``nan``, ``inf``, ``1e400``) is refused, as a bad value, whoever parsed it."""

    def __init__(self, kind: type):
        self.kind = kind
        self._typer = None  # typer's own coercion, built on first need

    def coerce(self, value, param, ctx):
        """The value in the parameter's type (typer's ``RuntimeParam.coerce``)."""
        if value is None:
            return () if self.kind is list else None
        if self.kind is list:  # a list of paths (nargs=-1)
            out = ([self._path(v, param, ctx) for v in value] if isinstance(value, (list, tuple))
                   and all(isinstance(v, str) and v for v in value) else _NOT_MINE)
        else:
            out = self._plain(value, param, ctx)
        if out is _NOT_MINE:
            if self._typer is None:
                from typer._coercion import build_runtime_param

                self._typer = build_runtime_param(param.type_descriptor)
            out = self._typer.coerce(value, param, ctx)
        if self.kind is float and isinstance(out, float) and not math.isfinite(out):
            # nan, inf, 1e400: no option means them; as a value they pass every range check (nan
            # compares false) and reach the library as a bbox of nans or an altitude of inf
            raise typer.BadParameter(f"{value!r} is not a finite number.", ctx=ctx, param=param)
        return out

    def _plain(self, value, param, ctx):
        kind = self.kind
        if isinstance(value, bool):
            return value if kind is bool else _NOT_MINE
        if kind is bool:
            return _NOT_MINE
        if kind is str:
            return value if isinstance(value, str) else _NOT_MINE
        if kind is float:
            if isinstance(value, float):
                return value
            if isinstance(value, int) or (isinstance(value, str) and _FLOAT.fullmatch(value)):
                f = float(value)
                return f if abs(f) < float("inf") else _NOT_MINE
            return _NOT_MINE
        if kind is int:
            if isinstance(value, int):
                return value
            return int(value) if isinstance(value, str) and _INT.fullmatch(value) else _NOT_MINE
        if isinstance(value, str) and value or isinstance(value, Path):
            return self._path(value, param, ctx)
        return _NOT_MINE

    @staticmethod
    def _path(value, param, ctx):
        """A path: typer's own checks (exists, readable, ...) on the Path pydantic makes of a str."""
        from typer._param_types import coerce_cli_path

        return coerce_cli_path(Path(value), param.type_descriptor.parameter_info, path_type=Path, param=param,
                               ctx=ctx)


def plain_coercion(command, ctx=None) -> None:
    """Give the command's parameters of a plain type (and its help option, which is read as None
    when not given) :class:`_PlainValue` coercion (a typer without the attributes this relies on
    keeps its own)."""
    params = list(getattr(command, "params", ()))
    if ctx is not None and hasattr(command, "get_help_option"):
        params.append(command.get_help_option(ctx))
    for p in params:
        desc = getattr(p, "type_descriptor", None)
        if desc is None or getattr(p, "_runtime_param", _NOT_MINE) is not None:
            continue
        info = desc.parameter_info
        if p.multiple or getattr(info, "parser", None) is not None or desc.file_annotation is not None:
            continue
        kind = desc.annotation
        if getattr(info, "path_type", None) is not None:
            continue
        if p.nargs == -1 and kind == list[Path]:
            p._runtime_param = _PlainValue(list)
        elif p.nargs == 1 and kind in (float, int, str, Path, bool):
            p._runtime_param = _PlainValue(kind)


class ShorevizGroup(TyperGroup):
    """The command group: its own options and the command that runs get :func:`plain_coercion`."""

    def parse_args(self, ctx, args):
        """Click's, the group's plain options coerced without pydantic."""
        plain_coercion(self, ctx)
        return super().parse_args(ctx, args)

    def resolve_command(self, ctx, args):
        """The command named by ``args`` (click's), its plain parameters coerced without pydantic."""
        name, cmd, rest = super().resolve_command(ctx, args)
        if cmd is not None:
            plain_coercion(cmd, ctx)
        return name, cmd, rest


HELP = "Correct a drone camera's yaw, pitch and roll by matching an ENC shoreline to the photo's edges."


def _global_options(
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Parse the charts again instead of reading the parsed-chart cache (shoreviz cache info), and write no cache entry.")] = False,
) -> None:
    if no_cache:  # in the environment, so that batch's worker processes inherit it
        os.environ["SHOREVIZ_NO_CACHE"] = "1"


def make_app() -> typer.Typer:
    """The application: its settings and global options, no command yet."""
    out = typer.Typer(cls=ShorevizGroup, add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                      help=HELP)
    out.callback()(_global_options)
    return out


app = make_app()  # the commands register on it when their modules are imported (shoreviz.cli.load_commands)

err_console = Console(stderr=True)


def fail(message: str, code: int = 2) -> NoReturn:
    """Print one error line and leave the command with ``code``."""
    err_console.print(f"[bold red]shoreviz: error:[/] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def _same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet)
        return os.path.abspath(a) == os.path.abspath(b)


def _file_in_the_way(path: Path) -> Path | None:
    """The nearest existing parent of ``path`` when it is not a folder (None otherwise)."""
    for parent in path.parents:
        if parent.exists() or parent.is_symlink():
            return None if parent.is_dir() else parent
    return None


def refuse_inputs_as_outputs(outputs: dict[str, object], inputs: dict[str, object]) -> None:
    """Fail (exit code 2) before anything runs when an output file (option name -> path, None or
    '-' for none) is bad input: a folder, or a path under a file (a file was asked for, and writing
    it would fail with exit 5 after the work), the same file as another output of the command (the one written
    last would replace the other; '-', standard output, for two of them), or a file given as an input (what it is -> path or None:
    writing the output would replace the user's file). Every command that writes a file passes
    all its output files here."""
    to_stdout = [option for option, out in outputs.items() if out is not None and str(out) == "-"]
    if len(to_stdout) > 1:  # two documents interleaved on one stream: neither could be read back
        fail(f"{' and '.join(to_stdout)} both name '-' (standard output); give at most one of them '-'")
    given = [(option, out) for option, out in outputs.items() if out is not None and str(out) != "-"]
    for option, out in given:
        if os.path.isdir(str(out)):
            fail(f"{out}: {option} names a folder; give the path of a file to write")
        under = _file_in_the_way(Path(str(out)))
        if under is not None:  # writing would fail late, in an errno's words ("File exists", "Not a directory")
            fail(f"{out}: {option} lies under {under}, which is a file, not a folder")
    for i, (option, out) in enumerate(given):
        for other, out2 in given[:i]:
            if _same_file(str(out), str(out2)):
                fail(f"{out}: {other} and {option} name the same file; one output would replace the other "
                     f"(give two paths)")
    for option, out in given:
        for what, path in inputs.items():
            if path is not None and _same_file(str(out), str(path)):
                fail(f"{out}: {option} names the {what} given as input; writing there would replace it "
                     f"(give another path)")


def parse_statuses(value: str, option: str = "--statuses") -> tuple[str, ...]:
    """``--statuses a,b`` as a tuple of status names, each one of :class:`shoreviz.status.Status`;
    exit code 2 naming the option, the bad name and the valid ones otherwise (a misspelt status
    would select no photo and the command would report on none)."""
    from ..status import Status  # (an enum, no numpy)

    names = tuple(s.strip() for s in value.split(",") if s.strip())
    valid = [s.value for s in Status]
    if not names:
        fail(f"{option} needs at least one status (one of {', '.join(valid)})")
    for name in names:
        if name not in valid:
            fail(f"{option}: unknown status {name!r}; the statuses are {', '.join(valid)}")
    return names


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
