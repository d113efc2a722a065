"""``shoreviz cache info`` and ``shoreviz cache clear``: the parsed-chart cache (shoreviz/sources/cache.py)."""

from typing import Annotated, Optional

import typer
from rich.console import Console

from .base import ShorevizGroup, app, console_for, refuse_inputs_as_outputs, write_json

cache_app = typer.Typer(cls=ShorevizGroup, no_args_is_help=True, help="The parsed-chart cache: where it is, its size; clear it.")
app.add_typer(cache_app, name="cache")


def _size(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{n / 1e3:.1f} kB"


@cache_app.command("info")
def info_cmd(
    json_out: Annotated[Optional[str], typer.Option("--json", help="Write the figures as JSON to PATH, or '-' for stdout.")] = None,
) -> None:
    """Where the parsed charts are kept, how many, their size, and whether the cache is used."""
    from ..sources import cache

    refuse_inputs_as_outputs({"--json": json_out}, {})
    i = cache.info()
    if json_out:
        write_json(json_out, i.as_dict())
    state = "on" if i.enabled else f"off ({cache.ENV_OFF} is set)"
    console_for(json_out).print(f"chart cache: {i.directory}\n{i.n_entries} entries, {_size(i.size_bytes)}; "
                                f"cache {state}; folder from {cache.ENV_DIR} or the user's cache folder",
                                highlight=False, soft_wrap=True)


@cache_app.command("clear")
def clear_cmd() -> None:
    """Remove every parsed chart from the cache (the next run parses the charts again)."""
    from ..sources import cache

    n, size = cache.clear()
    Console().print(f"removed {n} entries ({_size(size)}) from {cache.cache_dir()}", highlight=False, soft_wrap=True)
