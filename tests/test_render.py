"""mintet.render and ``mintet show``: the picture of one tetrahedralization and its mesh export."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction

import meshio
import numpy as np

from mintet.initializers import pulling
from mintet.points import sphere, write_points
from mintet.problem import prepare
from mintet.results import result_dict, write_json
from report_rows import run_main


def _volume6(P: np.ndarray, tet) -> Fraction:
    """Six times the signed volume of a tet, exactly: det[p1 - p0, p2 - p0, p3 - p0]."""
    p0, p1, p2, p3 = ([Fraction(float(x)) for x in P[i]] for i in tet)
    u, v, w = ([a - b for a, b in zip(q, p0)] for q in (p1, p2, p3))
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])


def test_show_writes_png_and_meshes_meshio_reads_back(tmp_path, capsys):
    problem = prepare(sphere(12, 3))
    T = pulling(problem)
    tets = T.tet_array()
    res = tmp_path / "r.json"
    write_json(res, result_dict(T, "pulling"))
    png = tmp_path / "t.png"
    # The result as stored is not all positively oriented, so the export has something to fix.
    assert {int(np.sign(_volume6(problem.points, t))) for t in tets.tolist()} == {-1, 1}
    for ext in (".vtu", ".vtk", ".msh", ".xdmf"):
        out_mesh = tmp_path / f"t{ext}"
        flag = "--vtu" if ext == ".vtu" else "--mesh"  # --vtu stays an alias of --mesh
        assert run_main(["show", str(res), "-o", str(png), flag, str(out_mesh)]) == 0
        out = capsys.readouterr().out
        assert f"tetrahedra={T.tetrahedra}" in out and f"internal_edges={T.internal_edges}" in out and "verified" in out
        assert out.rstrip().endswith(f"-> {png} and {out_mesh}")
        m = meshio.read(out_mesh)
        assert np.array_equal(m.points, problem.points), ext
        assert [c.type for c in m.cells] == ["tetra"], ext
        cells = m.cells[0].data
        # The same tets (as vertex sets, in the result's order), each positively oriented.
        assert [sorted(c) for c in cells.tolist()] == [sorted(t) for t in tets.tolist()], ext
        assert all(_volume6(m.points, c) > 0 for c in cells.tolist()), ext
        assert np.array_equal(m.point_data["point"], np.arange(problem.n)), ext
        assert np.array_equal(m.cell_data["tet"][0], np.arange(len(tets))), ext
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 5000
    assert not list(tmp_path.glob("*.h5"))  # XDMF keeps its arrays inline
    # An unknown mesh format: one line, exit 2, and nothing drawn.
    assert run_main(["show", str(res), "-o", str(tmp_path / "u.png"), "--mesh", str(tmp_path / "t.stl")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown mesh format '.stl'" in err and not (tmp_path / "u.png").exists()
    # A figure format matplotlib does not have (a ValueError traceback once): one line, exit 2, no file;
    # a figure in another format, or without an extension (png), is drawn whole.
    assert run_main(["show", str(res), "-o", str(tmp_path / "u.unknown")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no figure format 'unknown'; use one of" in err and ".svg" in err
    assert not list(tmp_path.glob("*u.unknown*"))
    for name, magic in (("f.svg", b"<?xml"), ("f.PNG", b"\x89PNG"), ("f", b"\x89PNG")):
        assert run_main(["show", str(res), "-o", str(tmp_path / name)]) == 0
        assert (tmp_path / name).read_bytes()[:5].startswith(magic), name
    capsys.readouterr()
    # A result without points cannot be drawn: one line, exit 2.
    (tmp_path / "np.json").write_text(json.dumps({"tets": [[0, 1, 2, 3]]}))
    assert run_main(["show", str(tmp_path / "np.json"), "-o", str(png)]) == 2
    assert "no 'points'" in capsys.readouterr().err


def test_show_needs_nothing_from_the_island_layer(tmp_path):
    # `mintet show` is geometry only: it must work where islands (and Ray) are not wanted.
    problem = prepare(sphere(8, 1))
    res = tmp_path / "r.json"
    write_json(res, result_dict(pulling(problem), "pulling"))
    code = ("import sys; from mintet.cli.main import main; "
            f"main(['show', {str(res)!r}, '-o', {str(tmp_path / 'p.png')!r}]); "
            "sys.exit(sorted(m for m in sys.modules if m.startswith('mintet.islands') or m.split('.')[0] == 'ray') or 0)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "p.png").stat().st_size > 5000


def test_show_writes_tetgen_node_and_ele_that_tetgen_and_meshio_read(tmp_path, capsys):
    problem = prepare(sphere(11, 2))
    T = pulling(problem)
    res = tmp_path / "r.json"
    write_json(res, result_dict(T, "pulling"))
    for name in ("m.node", "k.ele"):  # either extension writes the pair
        assert run_main(["show", str(res), "-o", str(tmp_path / "p.png"), "--mesh", str(tmp_path / name)]) == 0
        stem = tmp_path / name.split(".")[0]
        assert capsys.readouterr().out.rstrip().endswith(f"and {stem}.node + {stem}.ele")
        node = (stem.with_suffix(".node")).read_text().splitlines()
        assert node[1] == "11 3 0 0" and node[2].split()[0] == "0"  # no attributes, no markers, numbered from 0
        m = meshio.read(stem.with_suffix(".node"))
        assert np.array_equal(m.points, problem.points)
        cells = m.cells[0].data
        assert [sorted(c) for c in cells.tolist()] == [sorted(t) for t in T.tet_array().tolist()]
        assert all(_volume6(problem.points, c) > 0 for c in cells.tolist())  # TetGen's order is VTK's
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.ele", "k.node", "m.ele", "m.node", "p.png", "r.json"]


def test_show_draws_a_hull_result_on_its_corners_and_exports_every_input_point(tmp_path, capsys):
    P = np.vstack([sphere(12, 4), [[0.05, 0.0, -0.02]]])  # point 12 inside
    pts, res = tmp_path / "p.csv", tmp_path / "r.json"
    write_points(pts, P)
    assert run_main(["baseline", str(pts), "--hull", "-o", str(res)]) == 0
    capsys.readouterr()
    assert run_main(["show", str(res), "-o", str(tmp_path / "p.png"), "--mesh", str(tmp_path / "m.vtu")]) == 0
    assert "n=12 " in capsys.readouterr().out
    m = meshio.read(tmp_path / "m.vtu")
    data = json.loads(res.read_text())
    assert np.array_equal(m.points, P) and [sorted(c) for c in m.cells[0].data.tolist()] == \
        [sorted(t) for t in data["tets"]]
    data["corners"] = data["corners"][:-1]  # a result whose corners are not its points' hull corners
    res.write_text(json.dumps(data))
    assert run_main(["show", str(res), "-o", str(tmp_path / "q.png")]) == 2
    assert "'corners' are not the corners" in capsys.readouterr().err
