"""The repository's map: ARCHITECTURE.md names only files that exist, and nothing cites a
document or an issue outside the repository (module sizes and import circles: test_layout.py)."""

from __future__ import annotations

import re
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
SOURCES = ("mintet", "islands", "cli")


def _architecture() -> str:
    return (ROOT / "ARCHITECTURE.md").read_text()


def _named_paths(text: str) -> list[str]:
    """Every `backticked` token that looks like a repository path (a known top folder or a file with a suffix)."""
    paths = []
    for token in re.findall(r"`([^`\s]+)`", text):
        top = token.split("/")[0]
        if top in {*SOURCES, "tests", "results"} and "/" in token or re.fullmatch(r"[\w.-]+\.(md|toml)", token):
            paths.append(token)
    return paths


def test_architecture_is_short_and_names_only_files_that_exist():
    text = _architecture()
    assert len(text.splitlines()) <= 250
    named = _named_paths(text)
    assert len(named) > 40, "the map should name the files it describes"
    missing = [p for p in named if not (ROOT / p).exists()]
    assert missing == [], f"ARCHITECTURE.md names files that do not exist: {missing}"


def test_the_path_finder_sees_a_missing_file():
    # The check above must be able to fail: a made-up path is found and reported missing.
    named = _named_paths("see `mintet/core/nowhere.cpp` and `islands/` and `README.md` but not `x`")
    assert named == ["mintet/core/nowhere.cpp", "islands/", "README.md"]
    assert not (ROOT / named[0]).exists()


def test_every_algorithm_home_is_in_the_map():
    text = _architecture()
    for module in ("mintet/core/ga.cpp", "mintet/core/memetic.cpp", "mintet/core/anneal.cpp",
                   "mintet/core/mutation.cpp", "mintet/core/localsearch.cpp", "mintet/core/pricing.cpp",
                   "islands/migration.py", "islands/topology.py", "islands/methods.py", "mintet/certificate.py"):
        assert f"`{module}`" in text, module


def _source_files():
    for top in SOURCES:
        yield from sorted((ROOT / top).rglob("*.py"))
    yield from sorted((ROOT / "mintet" / "core").glob("*.[ch]pp"))


def test_code_and_readme_cite_the_repository_only():
    # DESIGN.md and the issue tracker are outside the repository: a reader cannot follow them.
    pattern = re.compile(r"DESIGN\.md|\bissue\s+#?\d+", re.IGNORECASE)
    texts = [*_source_files(), ROOT / "README.md", ROOT / "ARCHITECTURE.md",
             *sorted((ROOT / "islands" / "suites").glob("*.toml"))]
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in texts
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert hits == []


def test_readme_points_at_the_map():
    assert "ARCHITECTURE.md" in (ROOT / "README.md").read_text()
