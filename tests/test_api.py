"""The library: mintet.tetrahedralize / load_points / verify / hull_corners, their docstrings and README's example.

Also what the package promises around them: ``import mintet`` stays cheap, the
``py.typed`` marker ships, ``mintet --version`` and the result JSON's
``mintet_version`` and ``points_sha256``.
"""

from __future__ import annotations

import contextlib
import doctest
import hashlib
import importlib
import io
import json
import math
import os
import re
import struct
import subprocess
import sys
from fractions import Fraction
from importlib.metadata import version
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

import mintet
from mintet.certificate import check
from mintet.points import sphere, stacked, write_points
from mintet.problem import prepare
from mintet.solids import solid
from report_rows import run_main
from test_points import raises_one_line

README = Path(__file__).resolve().parents[1] / "README.md"


def _volume6(P, tet) -> Fraction:
    p0, p1, p2, p3 = ([Fraction(float(x)) for x in P[i]] for i in tet)
    u, v, w = ([a - b for a, b in zip(q, p0)] for q in (p1, p2, p3))
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])


def test_readme_library_example_runs_and_prints_what_it_says(tmp_path, monkeypatch):
    text = README.read_text()
    section = text[text.index("## Use it as a library"):text.index("## Commands")]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    P = solid("icosahedron").astype(np.float32)  # the example's part.stl: a binary STL, each corner repeated
    F = prepare(P.astype(np.float64)).hull.facets
    body = b"".join(b"\0" * 12 + P[f].astype("<f4").tobytes() + b"\0\0" for f in F)
    (tmp_path / "part.stl").write_bytes(b"\0" * 80 + struct.pack("<I", len(F)) + body)
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[:3] == ["5 True", "(5, 4) int64", "True"]
    assert lines[3].startswith("TetrahedralizeResult(n=12, tetrahedra=15, internal_edges=6, proven optimal")


@pytest.mark.parametrize("module", ["mintet", "mintet.api", "mintet.formats", "mintet.corners"])
def test_docstring_examples_run(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_import_mintet_loads_nothing_heavy():
    code = ("import sys, mintet; heavy = sorted(m for m in sys.modules if m.split('.')[0] in "
            "('numpy', 'scipy', 'ray', 'meshio', 'pandas') or m.startswith('mintet.') and m != 'mintet.errors'); "
            "print(heavy); assert mintet.InputError.__module__ == 'mintet.errors'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
    assert set(mintet.__all__) <= set(dir(mintet))
    with pytest.raises(AttributeError):
        mintet.no_such_thing  # noqa: B018


def test_package_ships_its_typing_marker_and_says_its_version(capsys):
    assert files("mintet").joinpath("py.typed").is_file()
    assert mintet.__version__ == version("mintet")
    assert run_main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"mintet, version {version('mintet')}"


def test_tetrahedralize_gives_positive_verified_proven_tets_with_a_certificate_that_checks():
    P = sphere(14, 5)
    r = mintet.tetrahedralize(P, seed=3)
    assert r.tets.dtype == np.int64 and r.tets.shape == (r.tetrahedra, 4)
    assert all(_volume6(P, t) > 0 for t in r.tets.tolist())  # positively oriented, exactly
    assert mintet.verify(P, r.tets) and np.array_equal(r.points, P)
    assert r.tetrahedra == r.internal_edges + len(P) - 3  # Euler
    assert r.proven and r.lower_bound == r.tetrahedra
    c = check(P, r.certificate, r.tetrahedra)
    assert c.ok and c.lower_bound == r.lower_bound
    assert repr(r) == (f"TetrahedralizeResult(n=14, tetrahedra={r.tetrahedra}, internal_edges={r.internal_edges}, "
                       "proven optimal, method='memetic', seed=3)")
    again = mintet.tetrahedralize(P, seed=3, prove="no")
    assert np.array_equal(again.tets, r.tets)  # the same seed, the same tets; the proof does not change them here
    assert again.lower_bound is None and again.certificate is None and not again.proven
    assert f"internal_edges={again.internal_edges}, no proof attempted, method=" in repr(again)


@pytest.mark.parametrize("k", [-1000, 1000])
def test_tetrahedralize_at_the_ends_of_the_float_range_is_the_unit_run_and_warns_nothing(k):
    """Scaling by 2**k keeps every orientation sign, so the run, its proof and its certificate are the
    unscaled ones; the float filters overflow or underflow there and must hand those signs to exact
    arithmetic quietly (a NaN compared as "sure" once gave a wrong hull facet)."""
    import warnings

    P = sphere(16, 2)
    unit = mintet.tetrahedralize(P, seed=1)
    Q = np.ldexp(P, k)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = mintet.tetrahedralize(Q, seed=1)
        assert np.array_equal(r.tets, unit.tets) and r.proven and r.lower_bound == unit.lower_bound
        assert mintet.verify(Q, r.tets) and check(Q, r.certificate, r.tetrahedra).ok


def test_tetrahedralize_methods_euler_and_bad_input():
    S = stacked(9, 2)
    r = mintet.tetrahedralize(S, prove="no")  # no internal edge: Euler proves it without the solver
    assert r.internal_edges == 0 and r.lower_bound == 6 and r.proven and r.certificate is None
    ga = mintet.tetrahedralize(sphere(10, 1), method="ga", prove=False)
    assert ga.method == "ga" and mintet.verify(sphere(10, 1), ga.tets)
    inside = np.vstack([solid("cube"), [[0.5, 0.5, 0.5]]])
    raises_one_line(lambda: mintet.tetrahedralize(inside), "point 8 is not in convex position (it lies inside the hull); "
                    "mintet.hull_corners(points) gives the corners of their hull")
    with pytest.raises(mintet.NotConvexError):  # an InputError of its own type, for the remedy
        mintet.tetrahedralize(np.vstack([solid("cube"), [[0.5, 0.5, 1.0]]]))  # on a facet, not its corner
    with pytest.raises(mintet.InputError) as bad:
        mintet.tetrahedralize([[0, 0, 0]] * 4)
    assert not isinstance(bad.value, mintet.NotConvexError) and "hull_corners" not in str(bad.value)
    raises_one_line(lambda: mintet.tetrahedralize(S, method="annealing"), "unknown method 'annealing'")
    raises_one_line(lambda: mintet.tetrahedralize(S, prove="maybe"), "prove must be")
    raises_one_line(lambda: mintet.tetrahedralize(S, method="ga", seconds=1.0),
                    "a time budget is for the anytime methods (memetic, islands); ga runs to its own end")
    raises_one_line(lambda: mintet.tetrahedralize(S, seed=1.5), "seed must be a non-negative integer, got 1.5")
    raises_one_line(lambda: mintet.tetrahedralize(S, seed=-1), "seed must be a non-negative integer, got -1")
    for seconds in ("1", True):  # a string compared with 0 deep in solve was a TypeError; True would be 1 s
        raises_one_line(lambda: mintet.tetrahedralize(S, seconds=seconds), "seconds must be a number of seconds or None")
    for seconds in (math.inf, math.nan, 0):  # inf reached int() in the anneal sizing: an OverflowError
        raises_one_line(lambda: mintet.tetrahedralize(S, seconds=seconds),
                        f"the time budget must be a positive, finite number of seconds, got {seconds}")
    assert mintet.tetrahedralize(S, seconds=np.float32(0.5)).internal_edges == 0
    raises_one_line(lambda: mintet.tetrahedralize([[0, 0, 0]] * 4), "duplicate points")
    corners = mintet.hull_corners(inside)
    assert corners.tolist() == list(range(8))
    assert mintet.tetrahedralize(inside[corners]).tetrahedra == 5


def test_tetrahedralize_can_be_stopped_and_refuses_bad_workers_address_and_stop():
    import threading
    import time

    P = sphere(30, 4)  # n <= 40: "auto" would prove it; a stopped search does not
    asked: list[float] = []

    def stop() -> bool:  # true half a second after the search first asks
        asked.append(time.monotonic())
        return asked[-1] - asked[0] >= 0.5

    t = time.monotonic()
    r = mintet.tetrahedralize(P, seconds=60, seed=2, stop=stop)
    assert time.monotonic() - t < 15 and len(asked) > 2
    assert r.interrupted and r.lower_bound is None and r.certificate is None and not r.proven
    assert mintet.verify(P, r.tets) and "interrupted, no proof attempted" in repr(r)
    # From another thread, as a GUI's button would: an Event's is_set is such a stop.
    button = threading.Event()
    threading.Timer(0.5, button.set).start()
    r = mintet.tetrahedralize(P, seconds=60, seed=2, stop=button.is_set)
    assert r.interrupted and mintet.verify(P, r.tets) and time.monotonic() - t < 30
    plain = mintet.tetrahedralize(P, seed=2, prove="no", stop=lambda: False)  # never true: the run without stop
    assert not plain.interrupted and np.array_equal(plain.tets, mintet.tetrahedralize(P, seed=2, prove="no").tets)
    raises_one_line(lambda: mintet.tetrahedralize(P, workers=0), "workers must be at least 1, got 0")
    raises_one_line(lambda: mintet.tetrahedralize(P, workers=2.0), "workers must be a positive integer, got 2.0")
    raises_one_line(lambda: mintet.tetrahedralize(P, method="ga", workers=2),
                    "several workers run the island methods (memetic, islands), not ga")
    raises_one_line(lambda: mintet.tetrahedralize(P, address=6379), "address must be a Ray address")
    raises_one_line(lambda: mintet.tetrahedralize(P, stop=True), "stop must be a function of no arguments")


def test_tetrahedralize_proves_up_to_40_points_by_default_and_its_result_is_frozen():
    import dataclasses

    at, above = sphere(40, 1), sphere(41, 1)
    r = mintet.tetrahedralize(at)  # the defaults: seed 0, "auto" proves n <= 40
    assert r.seed == 0 and r.lower_bound is not None and np.array_equal(r.tets, mintet.tetrahedralize(at, seed=0).tets)
    assert mintet.tetrahedralize(above).lower_bound is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.lower_bound = 0
    assert r != dataclasses.replace(r)  # by identity: its arrays have no single truth value
    weak = dataclasses.replace(r, lower_bound=r.tetrahedra - 1)  # as a proof cut short leaves it
    assert not weak.proven and f"lower bound {r.tetrahedra - 1}, method='memetic'" in repr(weak)
    raises_one_line(lambda: mintet.tetrahedralize(at, prove=[True]), "prove must be")


@pytest.mark.parametrize("method", ["memetic", "ga", "local-search"])
def test_tetrahedralize_reports_each_new_best_in_tetrahedra(method):
    P = sphere(24, 3)
    heard: list[tuple[float, int]] = []
    r = mintet.tetrahedralize(P, method=method, seed=1, prove="no", on_improvement=lambda s, t: heard.append((s, t)))
    counts = [t for _, t in heard]
    assert counts and counts == sorted(set(counts), reverse=True)  # each a new best, strictly fewer
    assert counts[-1] == r.tetrahedra and [s for s, _ in heard] == sorted(s for s, _ in heard)
    assert np.array_equal(r.tets, mintet.tetrahedralize(P, method=method, seed=1, prove="no").tets)
    raises_one_line(lambda: mintet.tetrahedralize(P, on_improvement=print, seed="1"), "seed must be")
    raises_one_line(lambda: mintet.tetrahedralize(P, on_improvement=5), "on_improvement must be a function")


@pytest.mark.ray
def test_tetrahedralize_on_two_ray_workers_gives_the_in_process_result():
    P = sphere(24, 3)
    here = mintet.tetrahedralize(P, method="islands", seed=5, prove="no")
    there = mintet.tetrahedralize(P, method="islands", seed=5, prove="no", workers=2)
    assert np.array_equal(here.tets, there.tets) and mintet.verify(P, there.tets)


def test_verify_says_why_and_refuses_bad_points():
    cube = solid("cube")
    good = mintet.tetrahedralize(cube).tets
    assert mintet.verify(cube, good).ok and mintet.verify(cube, good.tolist()).reason == ""
    assert mintet.verify(cube, good[:-1]).reason.endswith("(a gap)")
    assert mintet.verify(cube, [[0, 1, 2]]).reason == "tets must be a list of 4 indices each, got shape (1, 3)"
    assert mintet.verify(cube, [[0, 1, 2, 99]]).reason == "a tet refers to a point index outside 0..7"
    raises_one_line(lambda: mintet.verify(cube[:3], good), "at least 4 points")


def test_load_points_takes_a_path_of_any_kind_and_refuses_anything_else(tmp_path):
    path = tmp_path / "cube.csv"
    write_points(path, solid("cube"))
    for given in (path, str(path), os.fsencode(path)):
        assert np.array_equal(mintet.load_points(given), solid("cube"))
    for bad, name in ((None, "NoneType"), (5, "int"), (solid("cube"), "ndarray")):  # were TypeErrors from os.fspath
        raises_one_line(lambda: mintet.load_points(bad),
                        f"a points file must be given by its path (str or os.PathLike), got {name}")


def test_load_points_reads_every_format_like_read_points(tmp_path):
    P = sphere(9, 2)
    for ext in (".csv", ".npy", ".json", ".off"):
        write_points(tmp_path / f"p{ext}", P)
        assert np.array_equal(mintet.load_points(tmp_path / f"p{ext}"), P)
    raises_one_line(lambda: mintet.load_points(tmp_path / "p.dat"), "unknown extension '.dat'")
    # A mesh: its vertices, the exact repeat (vertex 5 = vertex 1) merged, the unused vertex 4 kept.
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nv 1 0 0\nf 1 2 3\nf 1 6 4\n")
    assert mintet.load_points(tmp_path / "m.obj").tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]
    raises_one_line(lambda: mintet.load_points(tmp_path / "none.stl"), "no such file")


def test_result_json_carries_the_version_and_the_hash_of_its_points(tmp_path, capsys):
    pts, res = tmp_path / "s.csv", tmp_path / "r.json"
    write_points(pts, sphere(10, 3))
    assert run_main(["baseline", str(pts), "-o", str(res)]) == 0
    data = json.loads(res.read_text())
    assert data["mintet_version"] == version("mintet")
    # The documented bytes: every point's x, y, z as little-endian doubles, point after point.
    raw = b"".join(struct.pack("<ddd", *p) for p in data["points"])
    assert data["points_sha256"] == hashlib.sha256(raw).hexdigest()
    assert run_main(["verify", str(pts), str(res)]) == 0
    capsys.readouterr()
    data["points_sha256"] = "0" * 64
    res.write_text(json.dumps(data))
    assert run_main(["verify", str(pts), str(res)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'points_sha256' is not the hash of its points" in err


@pytest.mark.parametrize("text, why", [
    (b"\x93NUMPY\x01\x00v\x00", "not a UTF-8 text file"),  # the points file given as the result, say
    ('{"tets": []}'.encode("utf-16"), "not a UTF-8 text file"),
    (b"[" * 100000 + b"]" * 100000, "nested too deeply"),
    (b'{"tets": [[0, 1, 2, 3]]', "not valid JSON"),
])
def test_a_result_file_that_is_not_json_text_is_one_error_line(tmp_path, capsys, text, why):
    """verify and show read RESULT.json; bytes that are not UTF-8 or JSON past Python's recursion limit
    were a traceback once (arguments given in the wrong order: ``mintet verify r.json points.npy``)."""
    pts, res = tmp_path / "s.csv", tmp_path / "r.json"
    write_points(pts, sphere(10, 3))
    res.write_bytes(text)
    for argv in (["verify", str(pts), str(res)], ["show", str(res), "-o", str(tmp_path / "x.png")]):
        assert run_main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("mintet: error: cannot read result") and why in err, err


@pytest.mark.parametrize("command", ["solve", "baseline", "exact"])
def test_an_output_path_that_cannot_be_written_is_refused_before_the_search(tmp_path, capsys, command):
    """A file where the result's folder should be: one error line, and nothing searched (it was found only
    after the search, as 'File exists')."""
    pts = tmp_path / "s.csv"
    write_points(pts, sphere(10, 3))
    out = tmp_path / "s.csv" / "r.json"
    assert run_main([command, str(pts), "-o", str(out)]) == 2
    got = capsys.readouterr()
    assert got.out == "" and got.err.count("\n") == 1, got
    assert f"cannot write result {str(out)!r}: {str(pts)!r} is a file, not a folder" in got.err
    deep = tmp_path / "a" / "b" / "r.json"  # a folder that is not there yet is made, as before
    assert run_main([command, str(pts), "-o", str(deep)]) == 0 and deep.is_file()


def test_prepare_output_says_why_a_folder_cannot_take_the_result(tmp_path, monkeypatch):
    from mintet import results as R

    out = tmp_path / "ro" / "r.json"
    monkeypatch.setattr(R.os, "access", lambda *a: False)  # as root every folder is writable: say it is not
    raises_one_line(lambda: R.prepare_output(out), f"cannot write result {str(out)!r}: the folder "
                    f"{str(out.parent)!r} is not writable")
    monkeypatch.undo()

    def denied(self, *a, **k):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(R.Path, "mkdir", denied)
    msg = raises_one_line(lambda: R.prepare_output(tmp_path / "x" / "r.json"))
    assert msg.endswith(": Permission denied"), msg


def test_write_json_indents_by_default_and_compact_is_one_line(tmp_path):
    from mintet.results import write_json

    obj = {"tets": [[0, 1, 2, 3]], "n": 4}
    write_json(tmp_path / "a.json", obj)
    write_json(tmp_path / "b.json", obj, compact=True)
    a, b = (tmp_path / "a.json").read_text(), (tmp_path / "b.json").read_text()
    assert json.loads(a) == json.loads(b) == obj
    assert a == json.dumps(obj, indent=1) + "\n" and b == '{"tets":[[0,1,2,3]],"n":4}\n'
