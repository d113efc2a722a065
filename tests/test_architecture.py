"""The import graph docs/layout.md describes: no cycles (lazy imports included), the
simulator outside the library, each heavy UI library in one package; and the house rules of
issue 19: no private name crosses modules, functions of at most 80 lines, no unused private
module-level name."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "shoreviz"


def _modules() -> dict[str, Path]:
    mods = {}
    for p in ROOT.rglob("*.py"):
        parts = p.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = p
    return mods


def _imports(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Every import of every module, at any depth of the code (lazy imports too)."""
    out: dict[str, set[str]] = {}
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        found: set[str] = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in mods]
                found.update(subs if len(subs) == len(node.names) else [target, *subs])
            elif isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
        out[m] = found
    return out


def test_no_import_cycles():
    mods = _modules()
    graph = {m: {d for d in deps if d in mods and d != m} for m, deps in _imports(mods).items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(w):] + [w]))
            if w not in state:
                visit(w)
        stack.pop()
        state[v] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_the_simulator_stays_outside_the_library():
    imports = _imports(_modules())
    users = sorted(m for m, deps in imports.items() if not m.startswith("shoreviz.synthetic")
                   and any(d == "shoreviz.synthetic" or d.startswith("shoreviz.synthetic.") for d in deps))
    assert all(m.startswith("shoreviz.cli.") for m in users), users
    # within the CLI, only the simulate/demo commands' modules
    assert set(users) <= {"shoreviz.cli.simulate"}, users


def test_heavy_libraries_are_imported_in_one_place():
    imports = _imports(_modules())
    for lib, home in (("rerun", "shoreviz.recording"), ("typer", "shoreviz.cli")):
        users = sorted(m for m, deps in imports.items() if any(d == lib or d.startswith(lib + ".") for d in deps))
        assert users and all(m == home or m.startswith(home + ".") for m in users), (lib, users)


def test_docs_layout_is_generated_from_the_current_code():
    import subprocess
    import sys

    tool = ROOT.parent / "tools" / "readme_layout.py"
    p = subprocess.run([sys.executable, str(tool), "--check"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


USE_CASES = ("shoreviz.drone", "shoreviz.ship", "shoreviz.positions")
SHARED = ("shoreviz.matcher", "shoreviz.cameras", "shoreviz.geo", "shoreviz.sources", "shoreviz.export")


def _within(mod: str, pkg: str) -> bool:
    return mod == pkg or mod.startswith(pkg + ".")


def test_at_most_eight_modules_at_the_top():
    top = sorted(p.name for p in ROOT.glob("*.py"))
    assert len(top) <= 8, top


def test_the_use_cases_never_import_each_other():
    imports = _imports(_modules())
    crossings = [(m, d) for m, deps in imports.items() for d in deps
                 for a in USE_CASES for b in USE_CASES
                 if a != b and _within(m, a) and _within(d, b)]
    assert not crossings, crossings


def test_the_shared_layers_import_no_use_case_and_no_interface():
    imports = _imports(_modules())
    above = (*USE_CASES, "shoreviz.recording", "shoreviz.cli", "shoreviz.synthetic")
    bad = [(m, d) for m, deps in imports.items() for d in deps
           if any(_within(m, s) for s in SHARED) and any(_within(d, u) for u in above)]
    assert not bad, bad


def _private_uses(mods: dict[str, Path]) -> set[tuple[str, str]]:
    """(module, "other.module._name") for each private name one module takes from another:
    ``from other import _name`` and ``other._name`` on an imported module."""
    out: set[tuple[str, str]] = set()
    private = lambda n: n.startswith("_") and not n.startswith("__")  # noqa: E731
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        tree = ast.parse(p.read_text())
        aliases: dict[str, str] = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for a in node.names:
                    if f"{target}.{a.name}" in mods:
                        aliases[a.asname or a.name] = f"{target}.{a.name}"
                    elif private(a.name) and target in mods and target != m:
                        out.add((m, f"{target}.{a.name}"))
            elif isinstance(node, ast.Import):
                aliases.update({a.asname or a.name: a.name for a in node.names if a.name in mods})
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and private(node.attr) and isinstance(node.value, ast.Name)
                    and aliases.get(node.value.id, m) != m):
                out.add((m, f"{aliases[node.value.id]}.{node.attr}"))
    return out


def test_no_module_uses_another_modules_private_names():
    uses = _private_uses(_modules())
    assert not uses, sorted(uses)


def test_the_private_name_check_finds_both_forms(tmp_path):
    pkg = tmp_path / "shoreviz"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "a.py").write_text("_x = 1\ny = 2\n")
    (pkg / "sub" / "b.py").write_text("from .a import _x, y\nfrom . import a\nz = a._x + a.y\n")
    mods = {"shoreviz": pkg / "__init__.py", "shoreviz.sub": pkg / "sub" / "__init__.py",
            "shoreviz.sub.a": pkg / "sub" / "a.py", "shoreviz.sub.b": pkg / "sub" / "b.py"}
    assert _private_uses(mods) == {("shoreviz.sub.b", "shoreviz.sub.a._x")}


MAX_FUNCTION_LINES = 80


def _long_functions(mods: dict[str, Path], limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """Functions and methods (nested ones too) longer than ``limit`` lines, from ``def`` to their last line."""
    out = []
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > limit:
                    out.append(f"{m}.{node.name}: {n} lines")
    return out


def test_functions_are_at_most_80_lines():
    long = _long_functions(_modules())
    assert not long, long


def test_the_length_check_counts_from_def_to_the_last_line(tmp_path):
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES - 1))
    (tmp_path / "a.py").write_text(f"def fits():\n{body}\n\ndef over():\n{body}    return 0\n")
    assert _long_functions({"a": tmp_path / "a.py"}) == [f"a.over: {MAX_FUNCTION_LINES + 1} lines"]


def _unused_private_names(mods: dict[str, Path]) -> list[str]:
    """Module-level private functions, classes and constants that their module never reads (dead code:
    nothing else may use them, test_no_module_uses_another_modules_private_names); a decorated function
    is registered by its decorator, and counts as used."""
    out = []
    for m, p in mods.items():
        tree = ast.parse(p.read_text())
        defined: list[str] = []
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and not node.decorator_list:
                defined.append(node.name)
            elif isinstance(node, ast.Assign):
                defined += [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                defined.append(node.target.id)
        read = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
        out += [f"{m}.{name}" for name in defined if name.startswith("_") and not name.startswith("__")
                and name not in read]
    return out


def test_no_unused_private_name():
    unused = _unused_private_names(_modules())
    assert not unused, unused


def test_the_unused_name_check_finds_a_dead_constant(tmp_path):
    (tmp_path / "a.py").write_text("_DEAD = 1\n_LIVE = 2\n\n\ndef _helper():\n    return _LIVE\n\n\n"
                                   "def f():\n    return _helper()\n")
    assert _unused_private_names({"a": tmp_path / "a.py"}) == ["a._DEAD"]
