"""Packaging: everything is importable under the one name ``mintet``; nothing else is installed."""

from __future__ import annotations

import subprocess
import sys


def _run(code: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd)


def test_islands_and_cli_import_only_as_parts_of_mintet(tmp_path):
    # From a folder outside the repository, as a user's script would.
    ok = _run("import mintet.islands.runner, mintet.islands.suite, mintet.cli.main, mintet._core", tmp_path)
    assert ok.returncode == 0, ok.stderr
    for name in ("islands", "cli", "islands.runner", "cli.main"):
        r = _run(f"import {name}", tmp_path)
        assert r.returncode != 0, f"'import {name}' worked: a top-level package leaked out of mintet"
        assert "ImportError" in r.stderr or "ModuleNotFoundError" in r.stderr


def test_builtin_suites_travel_with_the_package(tmp_path):
    r = _run("from mintet.islands.suite import builtin_suites, load_suite; "
             "names = builtin_suites(); assert {'smoke', 'paper-table'} <= set(names), names; "
             "print(len(load_suite('smoke').jobs()))", tmp_path)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout) > 0


def test_the_console_script_is_mintet_cli(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mintet.cli.main", "--version"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0 and "mintet" in r.stdout, r.stderr
