"""Readers of mesh files: STL (ASCII and binary), and OBJ, PLY, VTK, VTU, Gmsh and XDMF through meshio.

A mesh's vertices are the points; its faces or cells are not read beyond
what the format needs (they are only a hint, the hull is computed exactly).
Each reader returns the vertices as stored, a float64 (m, 3) array in file
order, with every repeat still there: merging exact repeats is
:func:`merge_repeats`' job, so that a note can say how many there were.

STL is read here rather than through meshio: meshio's ASCII reader takes
the last three tokens of any line ("vertex 1 2 3 4" would read as
(2, 3, 4)) and cannot refuse a garbled file, and its binary check falls
back to ASCII when the size does not match, which hides a truncated file.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import warnings

import numpy as np

from .text import Malformed, number

__all__ = ["read_stl", "read_meshio", "merge_repeats", "MESHIO_FORMATS"]

# extension -> (meshio's module name, the format's name in messages)
MESHIO_FORMATS = {
    ".obj": ("obj", "Wavefront OBJ"),
    ".ply": ("ply", "PLY"),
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


def read_meshio(path: str, ext: str) -> np.ndarray:
    """The points of a mesh file as meshio reads them, in file order, as exact doubles."""
    import meshio

    module, name = MESHIO_FORMATS[ext]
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
    return _exact_doubles(mesh.points, name)


def _reason(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    text = re.sub(r"^\[Errno \d+\] ", "", text)
    return f"{type(exc).__name__}: {text[:100]}" if text else type(exc).__name__


def _exact_doubles(points, name: str) -> np.ndarray:
    P = np.asarray(points)
    if P.size == 0:
        return np.zeros((0, 3))
    if P.ndim != 2 or P.shape[1] not in (2, 3, 4):
        raise Malformed(f"the {name} file's points have shape {P.shape}, expected (n, 3)")
    if P.shape[1] == 4:  # OBJ's optional weight w: accepted only as the default 1
        if not (P[:, 3] == 1).all():
            raise Malformed(f"a vertex has weight w = {P[P[:, 3] != 1][0, 3]!r}; only w = 1 is supported")
        P = P[:, :3]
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
