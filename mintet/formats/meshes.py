"""Readers of mesh files: STL and PLY (ASCII and binary), and VTK, VTU, Gmsh and XDMF through meshio.

A mesh's vertices are the points; its faces or cells are not read beyond
what the format needs (they are only a hint, the hull is computed exactly).
Each reader returns the vertices as stored, a float64 (m, 3) array in file
order, with every repeat still there: merging exact repeats is
:func:`merge_repeats`' job, so that a note can say how many there were.

STL and PLY are read here rather than through meshio: meshio's ASCII STL
reader takes the last three tokens of any line ("vertex 1 2 3 4" would
read as (2, 3, 4)) and cannot refuse a garbled file, its binary check falls
back to ASCII when the size does not match, which hides a truncated file;
its PLY reader loops forever on a header cut short, reads a binary file
cut at a record boundary as fewer vertices, and turns a word among ASCII
numbers into NaN.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import warnings

import numpy as np

from .strict import check_ascii
from .text import Malformed, number

__all__ = ["read_stl", "read_ply", "read_meshio", "merge_repeats", "MESHIO_FORMATS"]

# extension -> (meshio's module name, the format's name in messages)
MESHIO_FORMATS = {
    ".vtk": ("vtk", "legacy VTK"),
    ".vtu": ("vtu", "VTK XML (VTU)"),
    ".msh": ("gmsh", "Gmsh"),
    ".xdmf": ("xdmf", "XDMF"),
}

_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attributes", "<u2")])


def read_stl(path: str) -> tuple[np.ndarray, str]:
    """The corners of every triangle of an STL file (3 per triangle, in order) and 'ASCII' or 'binary'.

    Binary when the size is exactly 84 + 50 * (the count in bytes 80-83),
    ASCII when the file starts with 'solid' and is text, refused otherwise.
    """
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = fh.read(84)
        if size >= 84:
            count = int(np.frombuffer(head[80:84], "<u4")[0])
            if size == 84 + 50 * count:
                records = np.frombuffer(fh.read(50 * count), _STL_RECORD, count=count)
                return records["corners"].reshape(-1, 3).astype(np.float64), "binary"
        fh.seek(0)
        data = fh.read()
    if not data.lstrip()[:5].lower() == b"solid":
        if size >= 84:
            raise Malformed(f"not an STL file: as binary it announces {count} triangles "
                            f"({84 + 50 * count} bytes) but has {size} bytes, and it does not start with 'solid'")
        raise Malformed("not an STL file: too short for binary STL and it does not start with 'solid'")
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise Malformed("starts with 'solid' but is not ASCII text (a binary STL whose size does not "
                        "match its triangle count?)") from None
    return _read_ascii_stl(text), "ASCII"


_STL_GRAMMAR = ("facet", "outer", "vertex", "vertex", "vertex", "endloop", "endfacet")


def _read_ascii_stl(text: str) -> np.ndarray:
    """The vertex lines of ASCII STL, checked against its grammar (solid, facets of three vertices, endsolid)."""
    lines = [(k, line.split()) for k, line in enumerate(text.splitlines(), 1) if line.strip()]
    if not lines or lines[0][1][0].lower() != "solid":
        raise Malformed("an ASCII STL file starts with 'solid'")
    corners: list[list[float]] = []
    state = 0  # position in _STL_GRAMMAR
    ended = False
    for line_no, toks in lines[1:]:
        word = toks[0].lower()
        if ended:
            if word != "solid":  # some exporters write several solids into one file
                raise Malformed(f"line {line_no}: text after 'endsolid'")
            ended = False
            continue
        if state == 0 and word == "endsolid":
            ended = True
            continue
        want = _STL_GRAMMAR[state]
        if word != want:
            raise Malformed(f"line {line_no}: expected '{want}', got {' '.join(toks)[:50]!r}")
        if word == "facet":
            if len(toks) != 5 or toks[1].lower() != "normal":
                raise Malformed(f"line {line_no}: expected 'facet normal nx ny nz'")
            for t in toks[2:]:
                number(t, f"line {line_no}: normal component")
        elif word == "outer":
            if len(toks) != 2 or toks[1].lower() != "loop":
                raise Malformed(f"line {line_no}: expected 'outer loop'")
        elif word == "vertex":
            if len(toks) != 4:
                raise Malformed(f"line {line_no}: expected 'vertex x y z', got {len(toks) - 1} values")
            corners.append([number(t, f"line {line_no}:") for t in toks[1:]])
        elif len(toks) != 1:
            raise Malformed(f"line {line_no}: expected '{want}' alone")
        state = (state + 1) % len(_STL_GRAMMAR)
    if state != 0:
        raise Malformed("the last facet is not complete (truncated file?)")
    if not ended:
        raise Malformed("missing 'endsolid' (truncated file?)")
    return np.array(corners, dtype=np.float64).reshape(-1, 3)


_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2", "ushort": "u2",
    "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4",
    "double": "f8", "float64": "f8",
}


def _ply_header(fh) -> tuple[str, list[tuple[str, int, list]]]:
    """The PLY header: the format and the elements as (name, count, properties).

    A property is (name, type) or (name, (count type, item type)) for a list.
    """
    def line() -> list[str]:
        raw = fh.readline(4096)
        if not raw:
            raise Malformed("the header ends before 'end_header' (truncated file?)")
        try:
            return raw.decode("ascii").split()
        except UnicodeDecodeError:
            raise Malformed("the header is not ASCII text") from None

    if fh.readline(8).rstrip(b"\r\n") != b"ply":
        raise Malformed("a PLY file starts with the line 'ply'")
    fmt = None
    elements: list[tuple[str, int, list]] = []
    while True:
        toks = line()
        if not toks or toks[0] in ("comment", "obj_info"):
            continue
        if toks[0] == "end_header":
            break
        if toks[0] == "format":
            if len(toks) != 3 or toks[1] not in ("ascii", "binary_little_endian", "binary_big_endian") \
                    or toks[2] != "1.0":
                raise Malformed(f"unknown PLY format {' '.join(toks[1:])[:40]!r}")
            fmt = toks[1]
        elif toks[0] == "element":
            if len(toks) != 3 or not toks[2].isdigit():
                raise Malformed(f"expected 'element NAME COUNT', got {' '.join(toks)[:50]!r}")
            elements.append((toks[1], int(toks[2]), []))
        elif toks[0] == "property" and elements:
            if len(toks) == 5 and toks[1] == "list" and toks[2] in _PLY_TYPES and toks[3] in _PLY_TYPES:
                elements[-1][2].append((toks[4], (_PLY_TYPES[toks[2]], _PLY_TYPES[toks[3]])))
            elif len(toks) == 3 and toks[1] in _PLY_TYPES:
                elements[-1][2].append((toks[2], _PLY_TYPES[toks[1]]))
            else:
                raise Malformed(f"cannot read the property line {' '.join(toks)[:50]!r}")
        else:
            raise Malformed(f"unexpected header line {' '.join(toks)[:50]!r}")
    if fmt is None:
        raise Malformed("the header has no 'format' line")
    return fmt, elements


def read_ply(path: str) -> tuple[np.ndarray, str]:
    """The x, y, z properties of a PLY file's 'vertex' element (ASCII or binary) and the encoding."""
    with open(path, "rb") as fh:
        fmt, elements = _ply_header(fh)
        names = [e[0] for e in elements]
        if "vertex" not in names:
            raise Malformed("the header declares no 'vertex' element")
        props = elements[names.index("vertex")][2]
        pnames = [p[0] for p in props]
        for axis in "xyz":
            if pnames.count(axis) != 1 or isinstance(props[pnames.index(axis)][1], tuple):
                raise Malformed(f"the vertex element needs one scalar property {axis!r}")
        cols = [pnames.index(axis) for axis in "xyz"]
        data = fh.read()
    if fmt == "ascii":
        return _ply_ascii(data.decode("ascii", errors="replace"), elements, names.index("vertex"), cols), "ASCII"
    order = "<" if fmt == "binary_little_endian" else ">"
    return _ply_binary(data, order, elements, names.index("vertex"), cols), "binary"


def _ply_ascii(text: str, elements, vertex: int, cols: list[int]) -> np.ndarray:
    lines = iter(line.split() for line in text.splitlines() if line.strip())
    for k, (name, count, props) in enumerate(elements[: vertex + 1]):
        rows = []
        for i in range(count):
            toks = next(lines, None)
            if toks is None:
                raise Malformed(f"the file ends in element {name!r} at {i} of {count} (truncated?)")
            if k < vertex:
                continue
            if any(isinstance(t, tuple) for _, t in props) or len(toks) != len(props):
                raise Malformed(f"vertex {i} has {len(toks)} values, the header declares {len(props)} properties")
            rows.append([number(toks[c], f"vertex {i}:") for c in cols])
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def _ply_binary(data: bytes, order: str, elements, vertex: int, cols: list[int]) -> np.ndarray:
    """The vertices of binary PLY data, every element walked so that the data's size must match the header."""
    pos, out = 0, None
    for k, (name, count, props) in enumerate(elements):
        if all(not isinstance(t, tuple) for _, t in props):
            dtype = np.dtype([(f"p{j}", order + t) for j, (_, t) in enumerate(props)])
            if len(data) < pos + count * dtype.itemsize:
                raise Malformed(f"the file ends in element {name!r}: {count} records of {dtype.itemsize} bytes "
                                f"do not fit (truncated?)")
            if k == vertex:
                rec = np.frombuffer(data, dtype, count=count, offset=pos)
                out = np.column_stack([rec[f"p{c}"] for c in cols]).astype(np.float64)
            pos += count * dtype.itemsize
            continue
        if k == vertex:
            raise Malformed("list properties on vertices are not supported")
        for _ in range(count):  # records with lists: walked one by one
            for _, t in props:
                if isinstance(t, tuple):
                    size = np.dtype(t[0]).itemsize
                    if len(data) < pos + size:
                        raise Malformed(f"the file ends in element {name!r} (truncated?)")
                    items = int(np.frombuffer(data, order + t[0], count=1, offset=pos)[0])
                    pos += size + items * np.dtype(t[1]).itemsize
                else:
                    pos += np.dtype(t).itemsize
        if pos > len(data):
            raise Malformed(f"the file ends in element {name!r} (truncated?)")
    if pos != len(data):
        raise Malformed(f"{len(data) - pos} bytes follow the last element the header declares")
    return out


def read_meshio(path: str, ext: str) -> np.ndarray:
    """The points of a mesh file as meshio reads them, in file order, as exact doubles."""
    import meshio

    module, name = MESHIO_FORMATS[ext]
    check_ascii(path, ext)
    reader = getattr(meshio, module)
    # meshio reports some problems by printing (and one path exits); the message
    # the user sees is the one line below.  Any exception is a malformed file:
    # meshio's parsers raise whatever their numpy calls raise on garbage.
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            mesh = reader.read(path)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 -- see above
            raise Malformed(f"not a valid {name} file ({_reason(exc)})") from None
    points = np.asarray(mesh.points)
    # A garbled count makes meshio allocate the points it announces (zeros it never read): every
    # coordinate of a file takes at least a byte of it, so more coordinates than bytes is garbage.
    size = os.path.getsize(path)
    if points.size > size:
        raise Malformed(f"not a valid {name} file (it announces {len(points)} points but has only {size} bytes)")
    return _exact_doubles(points, name)


def _reason(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    text = re.sub(r"^\[Errno \d+\] ", "", text)
    return f"{type(exc).__name__}: {text[:100]}" if text else type(exc).__name__


def _exact_doubles(points, name: str) -> np.ndarray:
    P = np.asarray(points)
    if P.size == 0:
        return np.zeros((0, 3))
    if P.ndim != 2 or P.shape[1] not in (2, 3):
        raise Malformed(f"the {name} file's points have shape {P.shape}, expected (n, 3)")
    if P.shape[1] != 3:
        raise Malformed(f"the {name} file's points are {P.shape[1]}-dimensional, expected 3")
    if P.dtype.kind in "iu":
        big = np.abs(P.astype(object)) > 2**53
        if big.any():
            raise Malformed(f"an integer coordinate {P[big][0]} is too large to be exactly a double")
    elif P.dtype.kind != "f":
        raise Malformed(f"the {name} file's points are of type {P.dtype}, expected numbers")
    return np.ascontiguousarray(P, dtype=np.float64)  # float32 / float16 / small ints: exact


def merge_repeats(P: np.ndarray) -> np.ndarray:
    """Indices of the first occurrence of each distinct row, in file order (-0.0 equals 0.0)."""
    Z = P + 0.0  # -0.0 + 0.0 = 0.0: equal coordinates get equal bits
    _, first = np.unique(Z, axis=0, return_index=True)
    return np.sort(first)
