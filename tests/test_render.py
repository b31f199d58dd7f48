"""mintet.render and ``mintet show``: the picture of one tetrahedralization and its mesh export."""

from __future__ import annotations

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

from mintet.initializers import pulling
from mintet.points import sphere
from mintet.problem import prepare
from mintet.results import result_dict, write_json
from report_rows import run_main


def test_show_writes_png_and_vtu(tmp_path, capsys):
    problem = prepare(sphere(10, 3))
    T = pulling(problem)
    res = tmp_path / "r.json"
    write_json(res, result_dict(T, "pulling"))
    png, vtu = tmp_path / "t.png", tmp_path / "t.vtu"
    assert run_main(["show", str(res), "-o", str(png), "--vtu", str(vtu)]) == 0
    out = capsys.readouterr().out
    assert f"tetrahedra={T.tetrahedra}" in out and f"internal_edges={T.internal_edges}" in out and "verified" in out
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 5000
    root = ET.parse(vtu).getroot()
    assert root.get("type") == "UnstructuredGrid"
    piece = root.find("UnstructuredGrid/Piece")
    assert int(piece.get("NumberOfPoints")) == 10 and int(piece.get("NumberOfCells")) == T.tetrahedra
    arrays = {a.get("Name"): a.text.split() for a in piece.iter("DataArray")}
    assert len(arrays["Points"]) == 30
    assert len(arrays["connectivity"]) == 4 * T.tetrahedra and set(arrays["types"]) == {"10"}
    assert arrays["offsets"][-1] == str(4 * T.tetrahedra)
    # A result without points cannot be drawn: one line, exit 2.
    (tmp_path / "np.json").write_text(json.dumps({"tets": [[0, 1, 2, 3]]}))
    assert run_main(["show", str(tmp_path / "np.json"), "-o", str(png)]) == 2
    assert "no 'points'" in capsys.readouterr().err


def test_show_needs_nothing_from_the_island_layer(tmp_path):
    # `mintet show` is geometry only: it must work where islands (and Ray) are not wanted.
    problem = prepare(sphere(8, 1))
    res = tmp_path / "r.json"
    write_json(res, result_dict(pulling(problem), "pulling"))
    code = ("import sys; from cli.main import main; "
            f"main(['show', {str(res)!r}, '-o', {str(tmp_path / 'p.png')!r}]); "
            "sys.exit(sorted(m for m in sys.modules if m.split('.')[0] in ('islands', 'ray')) or 0)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "p.png").stat().st_size > 5000
