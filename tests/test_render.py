"""mintet.render and ``mintet show``: the picture of one tetrahedralization and its mesh export."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction

import meshio
import numpy as np

from mintet.initializers import pulling
from mintet.points import sphere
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
