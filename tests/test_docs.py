"""The README and the docs site agree with the repository: the README stays short, its links and
anchors resolve, CI installs and tests the way the README says, and every nav entry has its page.
(`mkdocs build --strict` in `.ci/run` checks the links inside the site.)"""

import re
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _slug(heading: str) -> str:
    """The anchor Python-Markdown's toc (mkdocs' default) gives a heading."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).replace("`", "")
    text = unicodedata.normalize("NFKD", text)
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _anchors(page: Path) -> set[str]:
    body = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.+?)\s*$", body, flags=re.M)}


def test_readme_is_at_most_20_kb():
    assert README.stat().st_size <= 20 * 1024, README.stat().st_size


def test_readme_links_and_anchors_resolve():
    broken = []
    for target in LINK.findall(README.read_text()):
        if re.match(r"[a-z]+:", target):
            continue  # an address on the web
        path, _, anchor = target.partition("#")
        page = ROOT / path if path else README
        if not page.exists():
            broken.append(target)
        elif anchor and page.suffix == ".md" and anchor not in _anchors(page):
            broken.append(target)
    assert not broken, broken


def test_slug_matches_mkdocs_anchors():
    assert _slug("Ship: bench_locate") == "ship-bench_locate"
    assert _slug("Projection centres: the 14 Brighton Beach photos") == \
        "projection-centres-the-14-brighton-beach-photos"
    assert _slug("`shoreviz correct`") == "shoreviz-correct"


def test_ci_installs_and_tests_as_the_readme_says():
    readme, ci = README.read_text(), (ROOT / ".ci" / "run").read_text()
    commands = [line.strip() for line in readme.splitlines() if line.startswith("    python3 -m venv .venv")]
    assert len(commands) == 2, commands  # the two set-up commands
    demo, tests = commands
    assert demo.endswith("pip install -e . && shoreviz demo"), demo
    install = re.search(r"pip install -e '(\.\[[^\]]*\])'", tests)
    assert install and tests.endswith("&& python -m pytest -q"), tests
    assert f"pip install -q -e '{install.group(1)}'" in ci, install.group(1)
    for extra in re.findall(r"pip install --no-deps '([^']+)'", tests):  # e.g. orthority without its opencv
        assert f"pip install -q --no-deps '{extra}'" in ci, extra
    assert re.search(r"^python -m pytest -q$", ci, flags=re.M)
    assert "pip install -q -e '.[docs]'" in ci and "mkdocs build --strict" in ci
    assert "pip install -e '.[docs]'" in readme and "mkdocs build --strict" in readme
    extras = set(install.group(1)[2:-1].split(","))
    pyproject = (ROOT / "pyproject.toml").read_text()
    missing = [e for e in extras if not re.search(rf"^{e} = \[", pyproject, flags=re.M)]
    assert not missing, missing


def test_every_nav_entry_has_its_page():
    nav = re.findall(r"^\s*- (?:[^:\n]+: )?(\S+\.md)\s*$", (ROOT / "mkdocs.yml").read_text(), flags=re.M)
    assert "index.md" in nav and "layout.md" in nav
    missing = [p for p in nav if not (ROOT / "docs" / p).exists()]
    assert not missing, missing
    commands = sorted(p.stem for p in (ROOT / "docs" / "commands").glob("*.md"))
    assert {"correct", "batch", "locate", "positions"} <= set(commands), commands


def test_every_command_has_its_page_and_a_row_in_the_readme():
    import typer.main

    from shoreviz.cli import app

    names = sorted(typer.main.get_command(app).commands)  # type: ignore[attr-defined]
    readme = README.read_text()
    no_page = [n for n in names if not (ROOT / "docs" / "commands" / f"{n}.md").exists()]
    no_row = [n for n in names if f"| [`{n}`](docs/commands/{n}.md) |" not in readme]
    assert not no_page and not no_row, (no_page, no_row)
