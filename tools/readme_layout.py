"""Print (or check) the docs' layout page (``docs/layout.md``), generated from the code.

One paragraph per package (its docstring's first sentence) with its modules in import
order: every module is listed after the modules it imports, so reading down follows the
direction of the data. Run ``python tools/readme_layout.py`` to print the section,
``--write`` to replace it in docs/layout.md, ``--check`` to fail when docs/layout.md is
stale (the test suite runs the check).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "shoreviz"
BEGIN, END = "<!-- layout: begin (tools/readme_layout.py) -->", "<!-- layout: end -->"


def _modules() -> dict[str, Path]:
    mods = {}
    for p in sorted(PKG.rglob("*.py")):
        parts = p.relative_to(ROOT).with_suffix("").parts
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return mods


def _deps(mods: dict[str, Path]) -> dict[str, set[str]]:
    out = {}
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        found = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
                found.update(subs if len(subs) == len(node.names) else [target, *subs])
        out[m] = {d for d in found if d in mods and d != m}
    return out


def _first_sentence(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    return doc.strip().split("\n")[0].strip()


# the order the data flow names (docs/layout.md); modules not named here follow by name
PREFERRED = ("errors", "io", "metadata", "cameras.base", "frames", "cameras.frame", "cameras.pose", "cameras",
             "chart", "projection", "structures", "shape", "edges", "score", "search", "refine", "observability",
             "params", "status", "resolve", "view", "catalog", "report", "assess", "pipeline", "batch", "reference",
             "evaluate", "recording")


def _order(mods: dict[str, Path], deps: dict[str, set[str]]) -> list[str]:
    """A topological order of the modules (imports first), ties broken by :data:`PREFERRED`."""
    def rank(m: str) -> tuple[int, str]:
        short = m.removeprefix("shoreviz.")
        hits = [i for i, p in enumerate(PREFERRED) if short == p or short.startswith(p + ".")]
        return (hits[0] if hits else len(PREFERRED), short)

    # a module needs its imports, but not the package it belongs to (its __init__ may import it)
    need = {m: {d for d in deps[m] if not m.startswith(d + ".") and d != "shoreviz"} for m in mods}
    order: list[str] = []
    while need:
        ready = sorted((m for m, ds in need.items() if not ds), key=rank)
        if not ready:
            raise SystemExit(f"import cycle among {sorted(need)}")
        order.append(ready[0])
        del need[ready[0]]
        for ds in need.values():
            ds.discard(ready[0])
    return order


def layout() -> str:
    """The Markdown of the layout page's generated part."""
    mods = _modules()
    deps = _deps(mods)
    packages = ["shoreviz"] + sorted(m for m, p in mods.items() if p.name == "__init__.py" and m != "shoreviz")
    order = [m for m in _order(mods, deps) if m not in ("shoreviz", "shoreviz.__main__")]
    lines = [BEGIN, "",
             "Generated from the code by `python tools/readme_layout.py --write`; the tests check that it is current.",
             "",
             "Packages:", ""]
    for pkg in packages:
        lines.append(f"- **`{pkg.replace('.', '/')}/`**: {_first_sentence(mods[pkg])}")
    lines += ["",
              "Modules in import order: each imports only modules above it (no cycles, lazy imports included: "
              "`tests/test_architecture.py`), so data flows down the list.", ""]
    for m in order:
        path = m.removeprefix("shoreviz.").replace(".", "/") + ("/__init__.py" if m in packages else ".py")
        lines.append(f"1. `{path}`: {_first_sentence(mods[m])}")
    lines += ["", END]
    return "\n".join(lines)


def main() -> int:
    """Print, write or check the section."""
    text = layout()
    page = ROOT / "docs" / "layout.md"
    if "--write" in sys.argv or "--check" in sys.argv:
        body = page.read_text()
        if BEGIN not in body or END not in body:
            print(f"{page}: no layout markers", file=sys.stderr)
            return 1
        a, b = body.index(BEGIN), body.index(END) + len(END)
        if "--check" in sys.argv:
            if body[a:b] != text:
                print(f"{page}: the layout is stale; run python tools/readme_layout.py --write",
                      file=sys.stderr)
                return 1
            return 0
        page.write_text(body[:a] + text + body[b:])
        return 0
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
