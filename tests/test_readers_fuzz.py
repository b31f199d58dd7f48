"""Fuzzed readers: truncated, garbled, empty, huge-number, NaN, wrong-dimension and mixed-type files.

One hypothesis test per reader (and encoding).  A clean file is written (by
meshio for the mesh formats, by hand otherwise) with one coordinate set to
a sentinel; the mutation replaces that coordinate's token by an overflowing
number, a NaN, an extra or a missing value or a word (its bytes, in binary
files), or truncates, garbles or empties the file.  Every outcome is either
an InputError of one line (and, through the command line, one error line
and exit status 2) or points that differ from the clean file's by no more
than the mutation can have changed: a truncated binary file or a replaced
coordinate never reads.  A reader that hangs fails after 20 s.

MINTET_FUZZ=N runs N examples per reader (default 8, a few seconds in all);
the report's longer run used MINTET_FUZZ=400.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import struct
import tempfile
from fractions import Fraction

import meshio
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mintet.cli.main import main
from mintet.errors import InputError
from mintet.formats import load
from mintet.points import sphere

EXAMPLES = int(os.environ.get("MINTET_FUZZ", "8"))
SENTINEL = 0.7109375  # 91/128: exact in float32, short in every text form, in no sphere set


def _tris(n: int) -> np.ndarray:
    return np.array([[i, (i + 1) % n, (i + 2) % n] for i in range(n)], dtype=np.int64)


def _meshio(fmt: str, ext: str, **options):
    def write(P: np.ndarray) -> bytes:
        with tempfile.TemporaryDirectory() as d, contextlib.redirect_stderr(io.StringIO()):
            path = os.path.join(d, "m" + ext)
            meshio.write(path, meshio.Mesh(P, [("triangle", _tris(len(P)))]), file_format=fmt, **options)
            with open(path, "rb") as fh:
                return fh.read()
    return write


def _gmsh40(binary: bool):
    """Gmsh 4.0, which meshio reads but writes only through its version module (meshio.write writes 4.1 or 2.2)."""
    from meshio.gmsh import _gmsh40

    def write(P: np.ndarray) -> bytes:
        with tempfile.TemporaryDirectory() as d, contextlib.redirect_stderr(io.StringIO()):
            path = os.path.join(d, "m.msh")
            _gmsh40.write(path, meshio.Mesh(P, [("triangle", _tris(len(P)))]), binary=binary)
            with open(path, "rb") as fh:
                return fh.read()
    return write


def _rows(fmt: str, P: np.ndarray) -> str:
    return "".join(fmt.format(k, *r) for k, r in enumerate(P.tolist()))


def _npy(P: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, P)
    return buf.getvalue()


def _stl_ascii(P: np.ndarray) -> bytes:
    facets = "".join("facet normal 0 0 1\n outer loop\n" + _rows("  vertex {1!r} {2!r} {3!r}\n", P[t])
                     + " endloop\nendfacet\n" for t in _tris(len(P)))
    return f"solid fuzz\n{facets}endsolid fuzz\n".encode()


def _stl_binary(P: np.ndarray) -> bytes:
    T = _tris(len(P))
    rec = np.zeros(len(T), dtype=[("n", "<f4", (3,)), ("c", "<f4", (3, 3)), ("a", "<u2")])
    rec["c"] = P[T]
    return b"\0" * 80 + struct.pack("<I", len(T)) + rec.tobytes()


def _exact(P: np.ndarray, w: str) -> list[list[str]]:
    return [[str(Fraction(x)) for x in r] + [w] for r in P.tolist()]


# reader -> (extension, writer, binary)
WRITERS = {
    "csv": (".csv", lambda P: ("x,y,z\n" + _rows("{1!r},{2!r},{3!r}\n", P)).encode(), False),
    "json": (".json", lambda P: json.dumps({"points": P.tolist()}).encode(), False),
    "polymake": (".json", lambda P: json.dumps({"_type": "polytope::Polytope<Rational>",
                                                "VERTICES": [[r[-1]] + r[:-1] for r in _exact(P, "1")]}).encode(), False),
    "topcom": (".topcom", lambda P: ("[" + ",".join("[" + ",".join(r) + "]" for r in _exact(P, "1")) + "]\n").encode(),
               False),
    "node": (".node", lambda P: (f"{len(P)} 3 0 0\n" + _rows("{0} {1!r} {2!r} {3!r}\n", P)).encode(), False),
    "npy": (".npy", _npy, True),
    "off": (".off", lambda P: (f"OFF\n{len(P)} 0 0\n" + _rows("{1!r} {2!r} {3!r}\n", P)).encode(), False),
    "obj": (".obj", _meshio("obj", ".obj"), False),
    "stl-ascii": (".stl", _stl_ascii, False),
    "stl-binary": (".stl", _stl_binary, True),
    "ply-ascii": (".ply", _meshio("ply", ".ply", binary=False), False),
    "ply-binary": (".ply", _meshio("ply", ".ply"), True),
    "vtk-ascii": (".vtk", _meshio("vtk", ".vtk", binary=False), False),
    "vtk-binary": (".vtk", _meshio("vtk", ".vtk"), True),
    "vtu-ascii": (".vtu", _meshio("vtu", ".vtu", binary=False), False),
    "vtu-binary": (".vtu", _meshio("vtu", ".vtu"), True),
    "msh-ascii": (".msh", _meshio("gmsh", ".msh", binary=False), False),
    "msh-binary": (".msh", _meshio("gmsh", ".msh"), True),
    "msh22-ascii": (".msh", _meshio("gmsh22", ".msh", binary=False), False),
    "msh22-binary": (".msh", _meshio("gmsh22", ".msh"), True),
    "msh40-ascii": (".msh", _gmsh40(False), False),
    "msh40-binary": (".msh", _gmsh40(True), True),
    "xdmf": (".xdmf", _meshio("xdmf", ".xdmf", data_format="XML"), False),
}

# Replacements of the sentinel's token: each makes the file wrong, so it must not read.
TOKENS = {
    "huge": ["1e999", "-1e400", "1" + "0" * 400, "1e309"],
    "nan": ["nan", "NaN", "-nan"],
    "wrong-dimension": ["0.25 0.25", ""],
    "mixed-type": ["abc", "true", "null", "0x1F", "1_0", "--1", "1..2", '"1"', "1e", "[1]", "{}"],
}
KINDS = ["truncated", "garbled", "empty", *TOKENS, "inserted"]


def _sentinel_text(data: bytes) -> bytes | None:
    for form in (repr(SENTINEL), f"{SENTINEL:.16e}", f"{SENTINEL:e}", str(Fraction(SENTINEL)), f"{SENTINEL:.11e}"):
        if form.encode() in data:
            return form.encode()
    return None


def _sentinel_bytes(data: bytes) -> tuple[bytes, str] | None:
    for code in ("<d", ">d", "<f", ">f"):
        if struct.pack(code, SENTINEL) in data:
            return struct.pack(code, SENTINEL), code
    return None


def mutate(data: bytes, binary: bool, kind: str, draw) -> tuple[bytes, bool]:
    """(mutated data, whether it must be refused)."""
    if kind == "empty":
        return b"", True
    if kind == "truncated":
        return data[: draw(st.integers(0, len(data) - 1))], False
    if kind in ("garbled", "inserted") or (binary and kind in ("wrong-dimension", "mixed-type")):
        i = draw(st.integers(0, len(data) - 1))
        junk = draw(st.binary(min_size=1, max_size=8))
        if kind == "inserted" and not binary:  # binary data shifted by a byte is other data, not an error
            return data[:i] + junk[:1] + data[i:], False
        return data[:i] + junk + data[i + len(junk):], False
    if binary:
        found = _sentinel_bytes(data)
        if found is None:
            return data, False
        old, code = found
        value = float("nan") if kind == "nan" else float("inf")
        return data.replace(old, struct.pack(code, value), 1), True
    old = _sentinel_text(data)
    assert old is not None, "every text writer writes the sentinel in one of the known forms"
    return data.replace(old, draw(st.sampled_from(TOKENS[kind])).encode(), 1), True


class _Hang(BaseException):
    """Raised by the alarm: not an Exception, so no reader's catch-all can swallow it."""


@contextlib.contextmanager
def _deadline(seconds: int):
    def ring(*_):
        raise _Hang()

    old = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _cli(path: str) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            main(["baseline", path])
            code = 0
        except SystemExit as exc:
            code = int(exc.code or 0)
    return code, err.getvalue()


def _one_error_line(err: str) -> bool:
    """stderr holds one error line, after any notes (a mesh's merged repeats)."""
    lines = err.splitlines()
    return (len(lines) >= 1 and lines[-1].startswith("mintet: error: ") and "Traceback" not in err
            and all(line.startswith("mintet: note: ") for line in lines[:-1]))


def _row_set(P: np.ndarray) -> set:
    return set(map(tuple, P.tolist()))


@pytest.mark.parametrize("reader", list(WRITERS))
def test_fuzzed_files_give_one_error_line_or_what_the_file_says(reader, tmp_path):
    ext, write, binary = WRITERS[reader]
    kinds = [k for k in KINDS if not (binary and k == "inserted")]

    @settings(max_examples=EXAMPLES, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(n=st.integers(4, 10), seed=st.integers(0, 2**16), at=st.integers(0, 29), kind=st.sampled_from(kinds),
           data=st.data())
    def run(n, seed, at, kind, data):
        P = sphere(n, seed).astype(np.float32).astype(np.float64)  # STL stores float32: the same points everywhere
        P[at % n, at % 3] = SENTINEL
        clean = write(P)
        path = str(tmp_path / ("f" + ext))
        with open(path, "wb") as fh:
            fh.write(clean)
        reference = load(path).points
        bad, must_refuse = mutate(clean, binary, kind, data.draw)
        with open(path, "wb") as fh:
            fh.write(bad)
        with _deadline(20):
            try:
                got = load(path).points
            except InputError as exc:
                msg = str(exc)
                assert msg and "\n" not in msg and path in msg, msg
                got = None
            code, err = _cli(path)
        if got is None:
            assert code == 2 and _one_error_line(err), err
            return
        assert not must_refuse, f"{kind}: read {len(got)} points from a file that is wrong"
        assert code in (0, 2) and "Traceback" not in err
        if code == 2:  # the points read, but are not in convex position: one error line all the same
            assert _one_error_line(err), err
        foreign = _row_set(got) - _row_set(reference)
        # a garbled run of up to 8 bytes spans at most 3 coordinates (binary wrong-dimension and mixed-type
        # files are garbled too: their layout has no tokens to replace)
        allowed = {"truncated": 0 if binary else 1, "inserted": 1}.get(kind, 3)
        assert len(foreign) <= allowed, f"{kind}: {len(foreign)} points the clean file does not have"

    run()


@pytest.mark.parametrize("reader", [r for r, (_, _, binary) in WRITERS.items() if not binary])
@pytest.mark.parametrize("token, value", [("1" + "0" * 150, 1e150), ("1" + "0" * 400, None)])
def test_a_long_number_is_read_exactly_or_refused(reader, token, value, tmp_path):
    """numpy's text parsing reads about 120 characters of a number: 1e150 written out in full read as 1e119
    from a Gmsh file (a fuzzed case, once).  Every text reader either reads such a literal exactly or refuses
    the file in one line; one that overflows a double (value None) is always refused."""
    ext, write, _ = WRITERS[reader]
    P = sphere(6, 0).astype(np.float32).astype(np.float64)
    P[5, 2] = SENTINEL
    clean = write(P)
    old = _sentinel_text(clean)
    path = tmp_path / ("f" + ext)
    path.write_bytes(clean.replace(old, token.encode(), 1))
    try:
        got = load(str(path)).points
    except InputError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc)
        code, err = _cli(str(path))
        assert code == 2 and _one_error_line(err), err
        return
    assert value is not None, f"{reader}: read a number that overflows a double"
    assert got[5, 2] == value and np.array_equal(got[:5], P[:5]), f"{reader}: read {got[5, 2]!r}, the file says {value!r}"


@pytest.mark.parametrize("where", ["announced", "in a block"])
def test_a_binary_gmsh_node_tag_beyond_what_meshio_could_allocate_is_one_error_line(where, tmp_path):
    """meshio allocates an integer per tag up to the largest: a garbled tag of 2**40 would take minutes."""
    ext, write, _ = WRITERS["msh-binary"]
    data = write(sphere(8, 0))
    at = data.index(b"$Nodes\n") + len(b"$Nodes\n")
    off = at + 3 * 8 if where == "announced" else at + 4 * 8 + 12 + 8  # the max tag, or the first block's first tag
    path = tmp_path / ("f" + ext)
    path.write_bytes(data[:off] + (2**40).to_bytes(8, "little") + data[off + 8:])
    with _deadline(20):
        with pytest.raises(InputError, match="node tag of 1099511627776"):
            load(str(path))
        code, err = _cli(str(path))
    assert code == 2 and _one_error_line(err), err


@pytest.mark.parametrize("reader", ["msh-ascii", "msh22-ascii", "msh40-ascii", "msh40-binary"])
def test_a_gmsh_node_tag_beyond_what_meshio_could_allocate_is_one_error_line_in_every_version(reader, tmp_path):
    """The same for ASCII 2.2, 4.0 and 4.1 and binary 4.0 (binary 2.2 requires tags 1 ... n itself).  A tag
    of 2**31 - 1 is the largest a 4.0 binary file holds; meshio would make a 16 GB array for it."""
    ext, write, binary = WRITERS[reader]
    data = write(sphere(8, 0))
    at = data.index(b"$Nodes\n") + len(b"$Nodes\n")
    top = 2**31 - 1
    if binary:  # 4.0: blocks and nodes (8 bytes each), a block's three ints and count, the first node's int tag
        off = at + 16 + 12 + 8
        bad = data[:off] + top.to_bytes(4, "little") + data[off + 4:]
    else:  # the first tag line: after the count (2.2), or after the header and the first block's line (4.x)
        lines = data[at:].split(b"\n")
        k = 1 if reader == "msh22-ascii" else 2
        lines[k] = b" ".join([str(top).encode()] + lines[k].split(b" ")[1:])
        bad = data[:at] + b"\n".join(lines)
    path = tmp_path / ("f" + ext)
    path.write_bytes(bad)
    with _deadline(20):
        with pytest.raises(InputError, match=f"node tag of {top}"):
            load(str(path))
        code, err = _cli(str(path))
    assert code == 2 and _one_error_line(err), err
    path.write_bytes(data)
    assert np.array_equal(load(str(path)).points, sphere(8, 0))


def _two_node_blocks(data: bytes, v41: bool) -> tuple[bytes, int]:
    """The one node block meshio writes split into blocks of 3 and n - 3 nodes (what Gmsh writes for a mesh of
    several entities), and the offset of the last node's tag.  4.1: four 8-byte counts, then a block's 8-byte
    tags and its coordinates; 4.0: two 8-byte counts, then (int tag, three doubles) records."""
    at = data.index(b"$Nodes\n") + len(b"$Nodes\n")
    head = 32 if v41 else 16
    n = int.from_bytes(data[at + 8:at + 16], "little")
    dim, entity, _ = struct.unpack("<3i", data[at + head:at + head + 12])
    body = at + head + 20  # after the block's three ints and its count

    def block(e: int, k: int) -> bytes:
        return struct.pack("<3iQ", dim, e, 0, k)
    if v41:
        tags, xyz, rest = data[body:body + 8 * n], data[body + 8 * n:body + 32 * n], data[body + 32 * n:]
        nodes = block(entity, 3) + tags[:24] + xyz[:72] + block(entity + 1, n - 3) + tags[24:] + xyz[72:]
        last = len(nodes) - 24 * (n - 3) - 8
    else:
        recs, rest = data[body:body + 28 * n], data[body + 28 * n:]
        nodes = block(entity, 3) + recs[:84] + block(entity + 1, n - 3) + recs[84:]
        last = len(nodes) - 28
    out = data[:at] + struct.pack("<Q", 2) + data[at + 8:at + head] + nodes
    return out + rest, at + head + last


@pytest.mark.parametrize("reader", ["msh-binary", "msh40-binary"])
def test_every_node_block_of_a_binary_gmsh_file_is_checked_to_its_last_tag(reader, tmp_path):
    """Tags are read from every block, at the right stride: a tag garbled in the last node of a second block is
    refused, and the clean two-block file reads back exactly."""
    ext, write, _ = WRITERS[reader]
    P = sphere(8, 0)
    data, last = _two_node_blocks(write(P), reader == "msh-binary")
    path = tmp_path / ("f" + ext)
    path.write_bytes(data)
    assert np.array_equal(load(str(path)).points, P)
    top, width = (2**40, 8) if reader == "msh-binary" else (2**31 - 1, 4)
    assert int.from_bytes(data[last:last + width], "little") == 8  # the last node's tag
    path.write_bytes(data[:last] + top.to_bytes(width, "little") + data[last + width:])
    with _deadline(20):
        with pytest.raises(InputError, match=f"node tag of {top}"):
            load(str(path))


def _nodes_lines(data: bytes) -> tuple[bytes, list[bytes], bytes]:
    at, end = data.index(b"$Nodes\n") + len(b"$Nodes\n"), data.index(b"$EndNodes")
    return data[:at], data[at:end].split(b"\n")[:-1], data[end:]


# damage -> the versions it applies to (4.0 reads a parametric block's nodes as 'tag x y z', as meshio does)
LAYOUT_DAMAGE = {
    "a node line after the last block": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a tag that is not a whole number": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a tag of 0": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a coordinate of 1_0": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a node line too long": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a node line too short": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a short header": ("msh-ascii", "msh22-ascii", "msh40-ascii"),
    "a short block line": ("msh-ascii", "msh40-ascii"),
    "a parametric block": ("msh-ascii",),
    "a block count beyond the section": ("msh-ascii", "msh40-ascii"),
}


@pytest.mark.parametrize("reader, damage", [(r, d) for d, rs in LAYOUT_DAMAGE.items() for r in rs])
def test_an_ascii_gmsh_node_section_out_of_layout_is_one_error_line(reader, damage, tmp_path):
    """meshio reads a node section by its counts and skips to $EndNodes, so a line past the last block would be
    dropped unread; it reads 4.0's numbers with float() ('1_0' is 10) and 2.2's tags as floats: each such file
    is refused rather than read another way.  Without the pre-check meshio reads 9 of these 26 files without a
    word (the line past the last block in every version, a tag of 0, 4.0's 1_0, 2.2's tag 1.5, a 4.1 block line
    of three numbers); the others it refuses in its own words, which do not say where."""
    ext, write, _ = WRITERS[reader]
    head, lines, tail = _nodes_lines(write(sphere(8, 0)))
    first = 1 if reader == "msh22-ascii" else 2  # the first tag line (after the count, or the header and a block)
    xyz = first if reader != "msh-ascii" else first + 8  # the first node's coordinates (4.1: after 8 tag lines)

    def edit(k: int, f) -> None:
        lines[k] = b" ".join(f(lines[k].split(b" ")))
    if damage == "a node line after the last block":
        lines.append(lines[-1])
    elif damage in ("a tag that is not a whole number", "a tag of 0"):
        edit(first, lambda t: [b"1.5" if "whole" in damage else b"0"] + t[1:])
    elif damage == "a coordinate of 1_0":
        edit(xyz, lambda t: t[:-3] + [b"1_0"] + t[-2:])
    elif damage == "a node line too long":
        edit(first, lambda t: t + [b"0.5"])
    elif damage == "a node line too short":
        edit(xyz, lambda t: t[:-1])
    elif damage == "a short header":
        edit(0, lambda t: t[:-1])
    elif damage == "a short block line":
        edit(1, lambda t: t[:3])
    elif damage == "a parametric block":
        edit(1, lambda t: t[:2] + [b"1"] + t[3:])
    else:
        edit(1, lambda t: t[:3] + [b"99999999999999"])
    path = tmp_path / ("f" + ext)
    path.write_bytes(head + b"\n".join(lines) + b"\n" + tail)
    with _deadline(20):
        with pytest.raises(InputError, match=r"\$Nodes"):
            load(str(path))
    code, err = _cli(str(path))
    assert code == 2 and _one_error_line(err), err


@pytest.mark.parametrize("reader", ["msh-binary", "msh40-binary"])
@pytest.mark.parametrize("damage", ["a block count beyond the file", "a parametric block"])
def test_a_binary_gmsh_node_block_out_of_layout_is_one_error_line(reader, damage, tmp_path):
    """A garbled block count must not make the tag check walk 2**40 tags; a parametric block (meshio reads
    none) is refused in words.  4.0 ignores the parametric flag, as meshio does: that file reads."""
    ext, write, _ = WRITERS[reader]
    P = sphere(8, 0)
    data = write(P)
    at = data.index(b"$Nodes\n") + len(b"$Nodes\n") + (32 if reader == "msh-binary" else 16)  # the first block
    off, value, width = (at + 12, 2**40, 8) if "count" in damage else (at + 8, 1, 4)
    path = tmp_path / ("f" + ext)
    path.write_bytes(data[:off] + value.to_bytes(width, "little") + data[off + width:])
    if damage == "a parametric block" and reader == "msh40-binary":
        assert np.array_equal(load(str(path)).points, P)
        return
    with _deadline(20):
        with pytest.raises(InputError, match="parametric" if "parametric" in damage else None):
            load(str(path))
        code, err = _cli(str(path))
    assert code == 2 and _one_error_line(err), err
