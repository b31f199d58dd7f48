"""mintet.formats: every reader and writer, on real files written by meshio and by hand.

Point lists refuse repeats, meshes merge exact repeats (first occurrence, file
order) and say how many; every malformed file is one InputError line naming
it.  The must-show solids run through the command line: an icosahedron STL,
a dodecahedron OBJ with pentagonal faces, a cube PLY and a cuboctahedron OFF
solve to their proven minima, and a mesh with an interior vertex needs --hull.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import struct
import tempfile
import warnings
from fractions import Fraction
from pathlib import Path

import meshio
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mintet.errors import InputError
from mintet.formats import READ_FORMATS, load
from mintet.points import FORMATS, GENERATORS, check_points, generate, read_points, sphere, write_points
from mintet.problem import prepare
from mintet.solids import solid
from report_rows import run_main
from test_points import TET, bits, raises_one_line


def meshio_write(path: Path, points, cells, **options) -> Path:
    """A mesh file written by meshio itself (its notice that PLY stores 32-bit indices silenced)."""
    with contextlib.redirect_stderr(io.StringIO()):
        meshio.write(path, meshio.Mesh(np.asarray(points, dtype=np.float64), cells), **options)
    return path


def binary_stl(path: Path, corners) -> Path:
    """A binary STL written by hand: 80-byte header (starting 'solid', as some exporters do), count, records."""
    C = np.asarray(corners, dtype=np.float32).reshape(-1, 3, 3)
    body = b"".join(struct.pack("<3f", 0, 0, 0) + c.astype("<f4").tobytes() + b"\0\0" for c in C)
    path.write_bytes(b"solid written by hand".ljust(80, b" ") + struct.pack("<I", len(C)) + body)
    return path


# ---------------------------------------------------------------------------
# the writers' formats round trip bit for bit (moved here from test_points.py)
# ---------------------------------------------------------------------------

AWKWARD = np.array(
    [
        [0.1, 1e-300, -0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0 / 3.0, 2.0 / 3.0, 5e-324],
        [-1e300, 1e-5, 123456789.123456789],
        [np.nextafter(1.0, 2.0), -2.2250738585072014e-308, 0.30000000000000004],
    ]
)


@pytest.mark.parametrize("ext", FORMATS)
def test_round_trip_bit_exact(tmp_path, ext):
    path = tmp_path / f"pts{ext}"
    write_points(path, AWKWARD)
    back = read_points(path)
    assert back.dtype == np.float64 and back.shape == AWKWARD.shape
    assert np.array_equal(bits(back), bits(AWKWARD))  # -0.0 keeps its sign bit
    assert os.listdir(tmp_path) == [path.name]  # no temp file left behind
    write_points(str(path), AWKWARD[::-1])  # overwrite in place, str path
    assert np.array_equal(bits(read_points(str(path))), bits(AWKWARD[::-1]))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(
    P=arrays(
        np.float64,
        st.tuples(st.integers(4, 9), st.just(3)),
        elements=st.floats(-1e100, 1e100, allow_nan=False, allow_subnormal=True),
        unique=True,
    )
)
def test_round_trip_property(P):
    try:
        check_points(P)
    except InputError:
        assume(False)
    with tempfile.TemporaryDirectory() as d:
        for ext in FORMATS:
            path = os.path.join(d, "p" + ext)
            write_points(path, P)
            assert np.array_equal(bits(read_points(path)), bits(P)), ext


def test_file_formats_look_right(tmp_path):
    P = np.array(TET)
    write_points(tmp_path / "a.csv", P)
    assert (tmp_path / "a.csv").read_text().splitlines()[0] == "x,y,z"
    write_points(tmp_path / "a.off", P)
    lines = (tmp_path / "a.off").read_text().splitlines()
    assert lines[0] == "OFF" and lines[1].split() == ["4", "0", "0"] and len(lines) == 6
    write_points(tmp_path / "a.json", P)
    assert json.loads((tmp_path / "a.json").read_text()) == {"points": TET}
    write_points(tmp_path / "a.npy", P)
    arr = np.load(tmp_path / "a.npy")
    assert arr.dtype == np.float64 and arr.shape == (4, 3)


def test_readers_accept_variants(tmp_path):
    (tmp_path / "a.off").write_text(
        "# a comment\nOFF  # header\n\n4 1 0\n0 0 0\n1 0 0  # vertex\n0 1 0\n0 0 1\n3 0 1 2\n"
    )
    assert np.array_equal(read_points(tmp_path / "a.off"), TET)
    (tmp_path / "b.off").write_text("OFF 4 0 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n")
    assert np.array_equal(read_points(tmp_path / "b.off"), TET)
    (tmp_path / "c.csv").write_text("x, y, z\n0,0,0\n1, 0, 0\n\n0,1,0\n0,0,1\n\n")
    assert np.array_equal(read_points(tmp_path / "c.csv"), TET)
    (tmp_path / "d.json").write_text(json.dumps({"points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], "tets": []}))
    assert np.array_equal(read_points(tmp_path / "d.json"), TET)
    (tmp_path / "E.CSV").write_text("x,y,z\n0,0,0\n1,0,0\n0,1,0\n0,0,1\n")
    assert np.array_equal(read_points(tmp_path / "E.CSV"), TET)
    (tmp_path / "f.xyz").write_text("# a cloud\nX Y Z\n0 0 0\n1\t0 0  # a tab\n\n0, 1, 0\n 0 0 1e0\n")
    assert np.array_equal(read_points(tmp_path / "f.xyz"), TET)
    (tmp_path / "g.TXT").write_text("0 0 0\n1 0 0\n0 1 0\n0 0 1")
    assert np.array_equal(read_points(tmp_path / "g.TXT"), TET)


@pytest.mark.parametrize(
    "name, content, needles",
    [
        ("f.csv", "x,y,z\n0,0,0\n4,5\n", ["line 3 has 2 values, expected 3"]),
        ("f.csv", "x,y,z\n0,0,0\n4,5,abc\n", ["line 3", "'abc' is not a number"]),
        ("f.csv", "x,y,z\n0,0,0\n1,0,0\n0,1,0\n1,1,0\n", ["invalid points", "coplanar"]),
        ("f.csv", "x,y,z\n0,0,0\n1,0,0\n0,1,0\n0,0,1\n1,0,0\n", ["duplicate points: 1 = 4"]),
        ("f.csv", "x,y,z\n", ["at least 4 points, got 0"]),
        ("f.json", "{bad", ["invalid JSON"]),
        ("f.json", '{"points": [[0,0,0],[1,0]]}', ["point 1 has 2 values, expected 3"]),
        ("f.json", '{"points": [[0,0,true]]}', ["point 0", "true is not a number"]),
        ("f.json", '{"points": [[0,0,"1"]]}', ["point 0", "is not a number"]),
        ("f.json", '{"pts": []}', ["expected"]),
        ("f.json", '{"points": [[0,0,NaN],[1,0,0],[0,1,0],[0,0,1]]}', ["non-finite", "point 0"]),
        ("f.off", "COFF\n4 0 0\n", ["'OFF'"]),
        ("f.off", "OFF\n", ["counts"]),
        ("f.off", "OFF\nfour 0 0\n", ["line 2", "counts"]),
        ("f.off", "OFF\n5 0 0\n0 0 0\n1 0 0\n", ["5 vertices"]),
        ("f.off", "OFF\n4 0 0\n0 0 0\n1 0 0 7\n0 1 0\n0 0 1\n", ["line 4 has 4 values, expected 3"]),
        ("f.xyz", "0 0 0\n1 0 0 255 0 0\n", ["line 2 has 6 values, expected 3"]),
        ("f.xyz", "0 0 0\nx y z\n", ["line 2: 'x' is not a number"]),  # a header only on the first line
        ("f.csv", "\n0,0,0\nx,y,z\n", ["line 3: 'x' is not a number"]),
        ("f.csv", "0,0," + "7" * 39 + "e\n", ["line 1: '" + "7" * 39 + "e' is not a number"]),
        ("f.txt", "0 0 " + "7" * 45 + "e\n", ["line 1: '" + "7" * 40 + "' is not a number"]),  # cut at 40
        ("f.txt", "x y z\n0 0 0\n1 0 zero\n", ["line 3", "'zero' is not a number"]),
        ("f.dat", "0 0 0\n", ["unknown extension '.dat'"]),
        ("f", "0 0 0\n", ["unknown extension"]),
        ("f.npy", "not numpy", ["not a .npy file"]),
        ("f.npy", "", ["not a .npy file"]),
    ],
)
def test_read_errors(tmp_path, name, content, needles):
    path = tmp_path / name
    path.write_text(content)
    raises_one_line(lambda: read_points(path), repr(str(path)), *needles)


def test_read_errors_binary_and_missing(tmp_path):
    np.save(tmp_path / "a.npy", np.zeros((4, 2)))
    raises_one_line(lambda: read_points(tmp_path / "a.npy"), "shape (4, 2)")
    np.save(tmp_path / "b.npy", np.array([{}], dtype=object), allow_pickle=True)
    raises_one_line(lambda: read_points(tmp_path / "b.npy"), "numeric")
    np.save(tmp_path / "c.npy", np.array([["a", "b", "c"]] * 4))
    raises_one_line(lambda: read_points(tmp_path / "c.npy"), "dtype")
    (tmp_path / "d.csv").write_bytes(b"\xff\xfe\x00\x01")
    raises_one_line(lambda: read_points(tmp_path / "d.csv"), "UTF-8")
    raises_one_line(lambda: read_points(tmp_path / "missing.csv"), "cannot read points from", "no such file")
    (tmp_path / "dir.csv").mkdir()
    raises_one_line(lambda: read_points(tmp_path / "dir.csv"), "cannot read points from", "directory")


def test_write_errors_leave_no_trace(tmp_path):
    target = tmp_path / "keep.csv"
    write_points(target, TET)
    before = target.read_bytes()
    raises_one_line(lambda: write_points(target, TET[:3]), "at least 4")
    raises_one_line(lambda: write_points(target, [[0, 0, 0]] * 5), "duplicate")
    raises_one_line(lambda: write_points(tmp_path / "x.txt", TET), "cannot write", "unknown extension")
    raises_one_line(lambda: write_points(tmp_path / "nodir" / "x.csv", TET), "cannot write", "no such directory")
    raises_one_line(lambda: write_points(tmp_path / "y.csv", [[np.nan, 0, 0]] * 4, check=False), "non-finite")
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["keep.csv"]


def test_write_unchecked_allows_degenerate_sets(tmp_path):
    # check=False lets tests build bad input files; reading them still validates.
    path = tmp_path / "flat.json"
    write_points(path, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], check=False)
    raises_one_line(lambda: read_points(path), "invalid points", "coplanar")


def test_generated_sets_round_trip(tmp_path):
    for kind in GENERATORS:
        P = generate(kind, 50, 1)
        for ext in FORMATS:
            path = Path(tmp_path) / f"{kind}{ext}"
            write_points(path, P)
            assert np.array_equal(bits(read_points(path)), bits(P))


# ---------------------------------------------------------------------------
# every format, from real files
# ---------------------------------------------------------------------------

SPHERE = sphere(9, 4)
TRIS = np.array([[i, (i + 1) % 9, (i + 2) % 9] for i in range(9)])


@pytest.mark.parametrize("name, options, fmt", [
    ("a.vtu", {}, "VTK XML (VTU)"),
    ("b.vtu", {"binary": False}, "VTK XML (VTU)"),
    ("c.vtu", {"compression": None}, "VTK XML (VTU)"),
    ("a.vtk", {}, "legacy VTK"),
    ("b.vtk", {"binary": False}, "legacy VTK"),
    ("a.msh", {"file_format": "gmsh"}, "Gmsh"),
    ("b.msh", {"file_format": "gmsh", "binary": False}, "Gmsh"),
    ("c.msh", {"file_format": "gmsh22", "binary": False}, "Gmsh"),
    ("d.msh", {"file_format": "gmsh22"}, "Gmsh"),
    ("a.xdmf", {"data_format": "XML"}, "XDMF"),
    ("a.ply", {}, "PLY (binary)"),
    ("b.ply", {"binary": False}, "PLY (ASCII)"),
    ("a.obj", {}, "Wavefront OBJ"),
    ("a.off", {}, "OFF"),
])
def test_meshio_files_read_back_their_vertices_exactly(tmp_path, name, options, fmt):
    path = meshio_write(tmp_path / name, SPHERE, [("triangle", TRIS)], **options)
    got = load(path)
    if name != "b.vtu":  # meshio's ASCII VTU writer keeps 12 digits: the file says other points
        assert np.array_equal(bits(got.points), bits(SPHERE)), name
    else:
        assert np.allclose(got.points, SPHERE, atol=1e-11, rtol=0)
    assert got.format == fmt and got.merged == 0 and got.note is None


@pytest.mark.parametrize("binary", [False, True])
def test_gmsh_4_0_files_read_back_their_vertices_exactly(tmp_path, binary):
    """Gmsh 4.0 lays out its nodes unlike 4.1 ('blocks nodes' and 'tag x y z' lines): an ASCII one was refused once."""
    from meshio.gmsh import _gmsh40  # meshio.write writes 4.1 or 2.2 only

    _gmsh40.write(tmp_path / "a.msh", meshio.Mesh(SPHERE, [("triangle", TRIS)]), binary=binary)
    got = load(tmp_path / "a.msh")
    assert np.array_equal(bits(got.points), bits(SPHERE)) and got.format == "Gmsh"


def test_tetgen_node_files_meshio_writes_read_back(tmp_path):
    meshio.write(tmp_path / "t.node", meshio.Mesh(SPHERE, [("tetra", np.array([[0, 1, 2, 3]]))]))
    assert np.array_equal(bits(read_points(tmp_path / "t.node")), bits(SPHERE))
    (tmp_path / "one.node").write_text("# 1-based, an attribute and a marker\n4 3 1 1\n1 0 0 0 7 1\n2 1 0 0 7 1\n"
                                       "3 0 1 0 7 0\n4 0 0 1 7 1\n")
    assert np.array_equal(read_points(tmp_path / "one.node"), TET)


def test_stl_ascii_and_binary_by_content_each_corner_merged(tmp_path):
    P = solid("icosahedron").astype(np.float32).astype(np.float64)  # STL stores float32
    F = prepare(P).hull.facets
    hand = binary_stl(tmp_path / "hand.stl", P[F])
    by_meshio = meshio_write(tmp_path / "m.stl", P, [("triangle", F)], binary=True)
    ascii_ = meshio_write(tmp_path / "a.stl", P, [("triangle", F)])
    order = list(dict.fromkeys(F.ravel().tolist()))  # the file order of first occurrences
    for path, fmt in ((hand, "STL (binary)"), (by_meshio, "STL (binary)"), (ascii_, "STL (ASCII)")):
        got = load(path)
        assert got.format == fmt and got.vertices == 60 and got.merged == 48
        assert np.array_equal(got.points, P[order]), path.name
        assert got.note == f"merged 48 exact repeats of vertices (60 vertices in the {fmt} file, 12 distinct points)"


def test_a_signalling_nan_is_one_error_line_and_no_warning(tmp_path):
    """A float32 signalling NaN warns when numpy widens it to float64; the user gets the error line only."""
    one = 0x3F800000  # 1.0 in float32; 0x7F800001 a signalling NaN
    P = np.array([[0x7F800001, 0, 0], [one, 0, 0], [0, one, 0], [0, 0, one]], dtype="<u4").view("<f4")
    stl = tmp_path / "snan.stl"  # what binary_stl writes, its float32 corners given as they are
    body = b"".join(struct.pack("<3f", 0, 0, 0) + c.tobytes() + b"\0\0" for c in (P[:3], P[1:]))
    stl.write_bytes(b"solid".ljust(80, b" ") + struct.pack("<I", 2) + body)
    npy = tmp_path / "snan.npy"
    np.save(npy, P)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        raises_one_line(lambda: load(stl), "non-finite coordinates (NaN or infinity) at vertex 0 of the file")
        raises_one_line(lambda: load(npy), "non-finite coordinates (NaN or infinity) at point 0")
        raises_one_line(lambda: check_points(np.load(npy)), "non-finite coordinates (NaN or infinity) at point 0")


def test_mesh_repeats_merge_with_signed_zero_and_unused_vertices_are_kept(tmp_path):
    # OBJ: vertex 4 repeats vertex 0 (as -0.0), vertex 5 is used by no face: kept, it is a point too.
    (tmp_path / "a.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv -0.0 0 0\nv 1 1 1\nf 1 2 3\n")
    got = load(tmp_path / "a.obj")
    assert got.points.tolist() == TET + [[1.0, 1.0, 1.0]] and got.merged == 1
    # A point list keeps refusing a repeat, naming both indices.
    (tmp_path / "a.csv").write_text("0,0,0\n1,0,0\n0,1,0\n0,0,1\n-0.0,0,0\n")
    raises_one_line(lambda: read_points(tmp_path / "a.csv"), "duplicate points: 0 = 4")


def test_topcom_and_polymake_are_exact(tmp_path):
    # TOPCOM's own input, as tests/test_topcom.py writes it: exact binary fractions, homogenizing 1.
    rows = ",".join("[" + ",".join(str(Fraction(float(x))) for x in p) + ",1]" for p in SPHERE)
    (tmp_path / "a.topcom").write_text(f"[{rows}]\n[[1,0,2,3,4,5,6,7,8]]\n")  # a symmetry group after it
    assert np.array_equal(bits(read_points(tmp_path / "a.topcom")), bits(SPHERE))
    (tmp_path / "w.topcom").write_text("[[0,0,0,2],[2,0,0,2],[0,1,0,1],[0,0,3/2,3/2]]")
    assert read_points(tmp_path / "w.topcom").tolist() == TET
    poly = {"_type": "polytope::Polytope<Rational>", "POINTS": [[1, 5, 5, 5]] * 5,
            "VERTICES": [["1", "0", "0", "0"], ["2", "2", "0", "0"], [1, 0, 1, 0], ["1", "0", "0", "1"], {"cols": 4}]}
    (tmp_path / "p.json").write_text(json.dumps(poly))
    assert read_points(tmp_path / "p.json").tolist() == TET  # VERTICES win over POINTS
    poly = {"_type": "polytope::Polytope<Float>", "POINTS": [[1.0] + p for p in SPHERE.tolist()]}
    (tmp_path / "f.json").write_text(json.dumps(poly))
    assert np.array_equal(bits(read_points(tmp_path / "f.json")), bits(SPHERE))


@pytest.mark.parametrize("name, content, needles", [
    ("a.topcom", "[[0,0,0,1],[1/3,0,0,1],[0,1,0,1],[0,0,1,1]]", ["row 1", "1/3", "not exactly a double"]),
    ("a.topcom", "[[0,0,0,0],[1,0,0,1],[0,1,0,1],[0,0,1,1]]", ["row 0", "ray"]),
    ("a.topcom", "[[0,0,0,1],[1,0,0,1],[0,1,0],[0,0,1,1]]", ["row 2 has 3 entries"]),
    ("a.topcom", "[[0,0,0,1],[1,0,0,1],[0,1,0,1],[0,0,1/0,1]]", ["divides by zero"]),
    ("a.topcom", "[[0,0,0,1],[1,0,0,1],[0,1,0,1],[0,0,1,1]", ["not closed"]),
    ("a.topcom", "[[[0,0,0,1]]]", ["two deep"]),
    ("a.topcom", "0 0 0 1", ["starts with '['"]),
    ("a.topcom", "[[0,0,0,1],[1,0,0,1],[0,1,0,1],[0,0,x,1]]", ["row 3", "'x' is not a rational"]),
    ("a.json", '{"_type": "polytope::Polytope<Rational>", "VERTICES": [["1","0","0"]]}', ["3 entries"]),
    ("a.json", '{"_type": "polytope::Polytope<Rational>", "VERTICES": [{"0": "1"}]}', ["sparse"]),
    ("a.json", '{"_type": "polytope::Polytope<Rational>", "VERTICES": [["0","1","0","0"]]}', ["ray"]),
    ("a.json", '{"_type": "polytope::Polytope<Rational>", "VERTICES": [["1","1/10","0","0"]]}', ["not exactly a double"]),
    ("a.json", '{"_type": "polytope::Polytope<Rational>"}', ["without a POINTS list"]),
    ("a.json", '{"points": [[0, 0, 1e999], [1, 0, 0], [0, 1, 0], [0, 0, 1]]}', ["non-finite", "point 0"]),
    ("a.json", '{"points": [[0, 0, ' + "1" * 400 + ']]}', ["too large"]),
    ("a.node", "4 3 0 0\n0 0 0 0\n1 1 0 0\n3 0 1 0\n4 0 0 1\n", ["line 4", "expected 2 (consecutive)"]),
    ("a.node", "4 2 0 0\n", ["dimension 2"]),
    ("a.node", "4 3 0 0\n0 0 0 0\n1 1 0 0\n", ["announces 4 points"]),
    ("a.node", "4 3 0 0\n0 0 0 0 9\n1 1 0 0\n2 0 1 0\n3 0 0 1\n", ["line 2 has 5 values, expected 4"]),
    ("a.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0 2\nv 0 0 1\n", ["line 3", "w = 2"]),
    ("a.obj", "v 0 0 0\nv 1 0\n", ["line 2", "2 values"]),
    ("a.obj", "v 0 0 0\nv 1_0 0 0\n", ["line 2", "'1_0' is not a number"]),
    ("a.obj", "v 0 0 0\nv 1e 0 0\n", ["'1e' is not a number"]),
    ("a.obj", "v 0 0 0\nvv 1 0 0\n", ["line 2", "'vv' is not an OBJ statement"]),
    ("a.stl", "solid x\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0 4\n",
     ["line 6", "expected 'vertex x y z', got 4 values"]),
    ("a.stl", "solid x\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n", ["not complete"]),
    ("a.stl", "solid x\nfacet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n endloop\n"
     "endfacet\n", ["missing 'endsolid'"]),
    ("a.stl", "solid x\nfacet normal 0 0 1\n outer loop\n vertex 0 0 0\n endloop\n", ["line 5", "expected 'vertex'"]),
    ("a.stl", "not an stl file at all, but long enough to be mistaken for a binary one if sized right....xyz",
     ["not an STL file", "announces"]),
    ("a.stl", "", ["too short for binary STL"]),
    ("a.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n",
     ["header ends before 'end_header'"]),
    ("a.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
     "end_header\n0 0 0\n1 0 0 5\n", ["vertex 1 has 4 values"]),
    ("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
     "end_header\n0 0 0\n1 0 0\n", ["ends in element 'vertex' at 2 of 3"]),
    ("a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float q\n"
     "end_header\n0 0 0\n", ["scalar property 'z'"]),
    ("a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
     "property float z\nend_header\n" + "\0" * 20, ["do not fit"]),
    ("a.vtk", "# vtk DataFile Version 5.1\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 double\n0 0 0 1 1e 0\n",
     ["POINTS", "'1e' is not a number"]),
    ("a.vtk", "# vtk DataFile Version 5.1\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 double\n0 0 0 1 0 0 7\n",
     ["more numbers follow"]),
    ("a.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1 2\n2 0 0 2\n1\n2\n0 0 0\n1 0 0 9\n$EndNodes\n",
     ["$Nodes", "lines of 3 coordinates"]),
    ("a.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n2\n1 0 0 0\n2 1 0 0 0\n$EndNodes\n", ["tag x y z"]),
    ("a.vtu", "<VTKFile><UnstructuredGrid", ["not well-formed XML"]),
    ("a.xdmf", "", ["not well-formed XML"]),
    ("a.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 nan\n3 0 1 2\n", ["non-finite", "vertex 3 of the file"]),
])
def test_malformed_files_are_one_line_naming_the_file(tmp_path, name, content, needles):
    path = tmp_path / name
    path.write_text(content)
    raises_one_line(lambda: read_points(path), repr(str(path)), *needles)


def test_binary_details(tmp_path):
    # A truncated binary STL: its count no longer matches its size, and it does not start with 'solid'.
    P = SPHERE.astype(np.float32)
    data = binary_stl(tmp_path / "a.stl", P[TRIS]).read_bytes()
    (tmp_path / "t.stl").write_bytes(b"\0" * 5 + data[5:-7])
    raises_one_line(lambda: read_points(tmp_path / "t.stl"), "announces 9 triangles (534 bytes) but has 527")
    # np.load ignores bytes after the data; a .npy with a byte spliced in is refused.
    write_points(tmp_path / "a.npy", SPHERE)
    raw = (tmp_path / "a.npy").read_bytes()
    (tmp_path / "b.npy").write_bytes(raw[:200] + b"\0" + raw[200:])
    raises_one_line(lambda: read_points(tmp_path / "b.npy"), "describes", "the file has")
    # A big-endian binary PLY whose faces come before its vertices (any element order is valid PLY).
    faces = struct.pack(">B3i", 3, 0, 1, 2) * 2
    verts = b"".join(struct.pack(">ddd", *p) for p in SPHERE.tolist())
    header = ("ply\nformat binary_big_endian 1.0\ncomment by hand\nelement face 2\n"
              "property list uchar int vertex_indices\nelement vertex 9\nproperty double x\nproperty double y\n"
              "property double z\nend_header\n").encode()
    (tmp_path / "be.ply").write_bytes(header + faces + verts)
    assert np.array_equal(bits(read_points(tmp_path / "be.ply")), bits(SPHERE))
    (tmp_path / "cut.ply").write_bytes(header + faces + verts[:-24])  # one vertex short, at a record boundary
    raises_one_line(lambda: read_points(tmp_path / "cut.ply"), "do not fit")


def test_extensions_and_their_names():
    assert set(READ_FORMATS) == {".csv", ".xyz", ".txt", ".npy", ".json", ".topcom", ".node", ".off", ".obj", ".stl", ".ply",
                                 ".vtk", ".vtu", ".msh", ".xdmf"}
    assert set(FORMATS) <= set(READ_FORMATS)
    assert [e for e, f in READ_FORMATS.items() if f.mesh] == [".off", ".obj", ".stl", ".ply", ".vtk", ".vtu",
                                                              ".msh", ".xdmf"]


# ---------------------------------------------------------------------------
# the must-show files through the command line
# ---------------------------------------------------------------------------


def _solve(capsys, path: Path, *extra: str) -> tuple[int, str, str]:
    code = run_main(["solve", str(path), "--seed", "1", *extra])
    out, err = capsys.readouterr()
    return code, out, err


def _cells(kind: str, P: np.ndarray) -> list:
    """Faces as a modeller would write them: the cube's squares, the dodecahedron's pentagons, else triangles."""
    if kind == "cube":
        return [("quad", np.array(prepare(P).hull.polygons))]
    if kind == "dodecahedron":  # float coordinates: mintet's hull is 36 triangles, the file still says pentagons
        return [("polygon", _dodecahedron_pentagons(P))]
    return [("triangle", prepare(P).hull.facets)]


@pytest.mark.parametrize("kind, name, options, minimum", [
    ("icosahedron", "ico.stl", {"binary": True}, 15),
    ("dodecahedron", "dodeca.obj", {}, 23),
    ("cube", "cube.ply", {}, 5),
    ("cuboctahedron", "cubocta.off", {}, 13),
])
def test_solids_from_mesh_files_solve_to_their_proven_minima(tmp_path, capsys, kind, name, options, minimum):
    P = solid(kind)
    path = meshio_write(tmp_path / name, P, _cells(kind, P), **options)
    if kind == "dodecahedron":
        assert sum(line.startswith("f ") and len(line.split()) == 6 for line in path.read_text().splitlines()) == 12
    code, out, err = _solve(capsys, path, "-o", str(tmp_path / "r.json"))
    assert code == 0, err
    assert f"tetrahedra={minimum} " in out and "proven optimal" in out, out
    note = (f"mintet: note: {path}: merged 48 exact repeats of vertices (60 vertices in the STL (binary) file, "
            "12 distinct points)\n") if name.endswith(".stl") else ""
    assert err == note
    assert run_main(["verify", str(path), str(tmp_path / "r.json")]) == 0
    assert f"valid: {minimum} tetrahedra" in capsys.readouterr().out
    assert run_main(["exact", str(path)]) == 0  # the exact solver reads meshes alike, with the same note
    out, err = capsys.readouterr()
    assert f"exact: certified  tetrahedra={minimum} " in out and err == note


def _dodecahedron_pentagons(P: np.ndarray) -> np.ndarray:
    """The 12 pentagons of the dodecahedron: the 5 vertices nearest each face normal, in cyclic order."""
    normals = np.array([np.roll((0.0, a, b * (1 + 5**0.5) / 2), r) for a in (1, -1) for b in (1, -1) for r in range(3)])
    faces = []
    for nrm in normals:
        top = np.argsort(-(P @ nrm))[:5]
        c = P[top].mean(axis=0)
        u = np.cross(nrm, [0.3, 0.5, 0.7])
        v = np.cross(nrm, u)
        ang = np.arctan2((P[top] - c) @ v, (P[top] - c) @ u)
        faces.append(top[np.argsort(ang)])
    return np.array(faces)


def test_an_interior_vertex_is_refused_without_hull_and_dropped_with_it(tmp_path, capsys):
    P = solid("icosahedron")
    # A volume mesh as FEM tools write it: the icosahedron coned from an interior vertex (index 5 of 13).
    F = prepare(P).hull.facets
    Q = np.insert(P, 5, [0.1, -0.05, 0.02], axis=0)
    lift = np.where(F >= 5, F + 1, F)
    path = meshio_write(tmp_path / "ball.vtu", Q, [("tetra", np.column_stack([lift, np.full(len(F), 5)]))])
    code, out, err = _solve(capsys, path)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "point 5 " in err.replace("points 5 ", "point 5 ") and "--hull" in err, err
    res = tmp_path / "r.json"
    code, out, err = _solve(capsys, path, "--hull", "-o", str(res))
    assert code == 0, err
    assert "n=12  tetrahedra=15 " in out and "proven optimal" in out
    assert err.strip() == ("mintet: note: --hull: dropped 1 of 13 points (inside the hull or on it without being a "
                           "corner); the result keeps the input's points and indices")
    data = json.loads(res.read_text())
    assert data["points"] == Q.tolist() and data["corners"] == [i for i in range(13) if i != 5]
    assert 5 not in {i for t in data["tets"] for i in t} and max(i for t in data["tets"] for i in t) == 12
    # verify needs --hull too; with it, the corners are computed again and the tets checked on them.
    assert run_main(["verify", str(path), str(res)]) == 2
    assert "--hull" in capsys.readouterr().err
    assert run_main(["verify", str(path), str(res), "--hull"]) == 0
    assert "valid: 15 tetrahedra, 6 internal edges (n=12)" in capsys.readouterr().out
    # A tet through the dropped point is refused by name.
    data["tets"][0][0] = 5
    res.write_text(json.dumps(data))
    assert run_main(["verify", str(path), str(res), "--hull"]) == 2
    assert "uses point 5, which is not a corner" in capsys.readouterr().err
    # baseline --hull drops it as well.
    assert run_main(["baseline", str(path), "--hull"]) == 0
    assert "pulling: n=12  tetrahedra=15" in capsys.readouterr().out
    # So does exact --hull; its certificate numbers the corners and verify --hull re-derives it.
    assert run_main(["exact", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--hull" in err, err
    assert run_main(["exact", str(path), "--hull", "-o", str(res)]) == 0
    out, err = capsys.readouterr()
    assert "exact: certified  tetrahedra=15 " in out and "dropped 1 of 13 points" in err
    data = json.loads(res.read_text())
    assert data["points"] == Q.tolist() and 5 not in {i for t in data["tets"] for i in t}
    assert run_main(["verify", str(path), str(res), "--hull"]) == 0
    assert "optimal (certificate checks)" in capsys.readouterr().out


# ---------------------------------------------------------------------------
# hull_corners against an independent exact test (Caratheodory)
# ---------------------------------------------------------------------------


def _det(a, b, c, d) -> int:
    """det[b - a, c - a, d - a] of integer points, in Python integers."""
    u, v, w = ([q[i] - a[i] for i in range(3)] for q in (b, c, d))
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])


def _in_hull_of(p, others) -> bool:
    """Is the integer point p in the convex hull of the (integer) others, which span space?

    Caratheodory: then p lies in a closed tetrahedron of four of them that is not flat (a simplex of
    fewer points extends to one), i.e. replacing any corner by p never flips the volume's sign.
    """
    from itertools import combinations

    for a, b, c, d in combinations(others, 4):
        vol = _det(a, b, c, d)
        if vol and all(x * vol >= 0 for x in (_det(p, b, c, d), _det(a, p, c, d), _det(a, b, p, d), _det(a, b, c, p))):
            return True
    return False


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(st.lists(st.tuples(*[st.integers(0, 3)] * 3), min_size=5, max_size=9, unique=True))
def test_hull_corners_are_exactly_the_points_outside_the_hull_of_the_others(grid):
    from mintet.corners import hull_corners

    P = np.array(grid, dtype=np.float64)
    try:
        check_points(P)
    except InputError:
        assume(False)
    want = [i for i in range(len(grid)) if not _in_hull_of(grid[i], grid[:i] + grid[i + 1:])]
    assert hull_corners(P).tolist() == want
    prepare(P[want])  # the corners are in convex position: a valid input


def test_hull_corners_exact_placing_agrees_with_the_certified_path():
    from mintet.corners import _placing_corners, hull_corners

    cube = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    P = np.vstack([cube, [[0.5, 0.5, 0.5], [0.5, 0.5, 1.0], [0.5, 0.0, 0.0], [1.0, 0.5, 0.5]]])
    for order in (np.arange(12), np.arange(12)[::-1].copy(), np.random.default_rng(3).permutation(12)):
        assert _placing_corners(P, order).tolist() == list(range(8))
    R = sphere(300, 2) * np.random.default_rng(4).uniform(0.5, 1.0, (300, 1))
    assert np.array_equal(_placing_corners(R, np.arange(300)), hull_corners(R))
