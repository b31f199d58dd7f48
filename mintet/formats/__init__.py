"""Point files: every format mintet reads, chosen by extension (and by content where that is ambiguous).

:func:`read_points` returns the validated points of a file; :func:`load`
returns them with what the reader noticed (the format, how many repeated
vertices of a mesh it merged).  :func:`write_points` writes .csv, .npy,
.json or .off atomically, with floats in their shortest round-trip form, so
a write/read cycle is bit-exact.

Point lists (.csv, .xyz / .txt, .npy, .json, .topcom, .node) state each point once: a
repeated point is refused, as it is from an array.  Meshes (.obj, .stl,
.ply, .off, .vtk, .vtu, .msh, .xdmf) store vertices for their faces: exact
repeats (an STL lists every triangle's three corners) are merged, keeping
the first occurrence, so point k of the result is the k-th distinct vertex
in file order.  Vertices no face uses are kept: they are points of the
input like any other (a point inside the hull is then refused, or dropped
by ``--hull``).  Faces are never read for geometry: the hull is computed
exactly from the points.

>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "tet.csv")
>>> write_points(path, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
>>> read_points(path).shape
(4, 3)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike

from mintet.atomic import replacing
from mintet.errors import InputError
from mintet.points import _as_float_array, check_points

from . import meshes, text
from .text import Malformed

__all__ = ["PointFile", "load", "read_points", "write_points", "READ_FORMATS", "FORMATS"]

#: Extensions :func:`write_points` writes (and :func:`read_points` reads back bit for bit).
FORMATS = (".csv", ".npy", ".json", ".off")


@dataclass(frozen=True)
class _Format:
    name: str
    mesh: bool  # vertices of a mesh: exact repeats merged
    read: Callable[[str], tuple[np.ndarray, str]]  # path -> (raw (m, 3) rows, a detail for the name)


def _text_reader(parse: Callable[[str], np.ndarray]) -> Callable[[str], tuple[np.ndarray, str]]:
    def read(path: str) -> tuple[np.ndarray, str]:
        try:
            with open(path, encoding="utf-8-sig") as fh:
                content = fh.read()
        except UnicodeDecodeError:
            raise Malformed("not a UTF-8 text file") from None
        return parse(content), ""
    return read


def _read_npy(path: str) -> tuple[np.ndarray, str]:
    fmt = np.lib.format
    with open(path, "rb") as fh:
        # np.load would otherwise try to unpickle anything without the magic.
        if fh.read(6) != b"\x93NUMPY":
            raise Malformed("not a .npy file")
        fh.seek(0)
        try:
            version = fmt.read_magic(fh)
            header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            header(fh)
            start = fh.tell()
            fh.seek(0)
            arr = fmt.read_array(fh, allow_pickle=False)
        except EOFError:
            raise Malformed("truncated .npy file") from None
        except Exception:  # noqa: BLE001 -- numpy's header parser raises what ast and tokenize raise on garbage
            raise Malformed("not a plain numeric .npy array (a corrupt header, objects, or truncated data)") from None
    size = os.path.getsize(path)
    if size != start + arr.nbytes:  # np.load ignores bytes after the data: a file cut short or spliced
        raise Malformed(f"the header describes {start + arr.nbytes} bytes, the file has {size}")
    if arr.dtype.kind not in "iuf":
        raise Malformed(f"array has dtype {arr.dtype}, expected numbers")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise Malformed(f"array has shape {arr.shape}, expected (n, 3)")
    if arr.dtype.kind in "iu" and arr.size and int(np.abs(arr.astype(object)).max()) > 2**53:
        raise Malformed("an integer coordinate is too large to be exactly a double")
    return arr.astype(np.float64), ""


def _meshio_reader(ext: str) -> Callable[[str], tuple[np.ndarray, str]]:
    return lambda path: (meshes.read_meshio(path, ext), "")


#: Every extension :func:`read_points` knows, with the format's name.
READ_FORMATS: dict[str, _Format] = {
    ".csv": _Format("CSV", False, _text_reader(text.read_csv)),
    ".xyz": _Format("XYZ text", False, _text_reader(text.read_xyz)),
    ".txt": _Format("XYZ text", False, _text_reader(text.read_xyz)),
    ".npy": _Format("NumPy .npy", False, _read_npy),
    ".json": _Format("JSON", False, _text_reader(text.read_json)),
    ".topcom": _Format("TOPCOM", False, _text_reader(text.read_topcom)),
    ".node": _Format("TetGen .node", False, _text_reader(text.read_node)),
    ".off": _Format("OFF", True, _text_reader(text.read_off)),
    ".obj": _Format("Wavefront OBJ", True, _text_reader(text.read_obj)),
    ".stl": _Format("STL", True, meshes.read_stl),
    ".ply": _Format("PLY", True, meshes.read_ply),
    **{ext: _Format(name, True, _meshio_reader(ext)) for ext, (_, name) in meshes.MESHIO_FORMATS.items()},
}


@dataclass(frozen=True)
class PointFile:
    """The points of a file (validated, repeats of a mesh merged) and what reading them showed."""

    points: np.ndarray
    format: str  # e.g. "STL (binary)"
    vertices: int  # vertices as stored (an STL: three per triangle)

    @property
    def merged(self) -> int:
        """How many stored vertices repeated an earlier one exactly (merged into it)."""
        return self.vertices - len(self.points)

    @property
    def note(self) -> str | None:
        """One line about the merge, or None when nothing was merged."""
        if not self.merged:
            return None
        return (f"merged {self.merged} exact repeats of vertices ({self.vertices} vertices in the {self.format} "
                f"file, {len(self.points)} distinct points)")


def _extension(path: str) -> str:
    return os.path.splitext(path)[1].lower()


def load(path: str | os.PathLike) -> PointFile:
    """Read and validate the points of a file in any format of READ_FORMATS (by extension).

    InputError ("cannot read points from 'f': ...") for a missing file, an
    unknown extension or malformed content; ("invalid points in 'f': ...")
    when the points themselves are refused (check_points).
    """
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise InputError(f"a points file must be given by its path (str or os.PathLike), got {type(path).__name__}")
    name = os.fsdecode(path)
    ext = _extension(name)
    prefix = f"cannot read points from {name!r}"
    fmt = READ_FORMATS.get(ext)
    try:
        if fmt is None:
            raise Malformed(f"unknown extension {ext or '(none)'!r}; use one of {', '.join(READ_FORMATS)}")
        # A float32 signalling NaN warns when widened; the check below names the vertex instead.
        with np.errstate(invalid="ignore", over="ignore"):
            raw, detail = fmt.read(name)
    except Malformed as e:
        raise InputError(f"{prefix}: {e}") from None
    except FileNotFoundError:
        raise InputError(f"{prefix}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{prefix}: is a directory") from None
    except MemoryError:
        raise InputError(f"{prefix}: the file announces more data than fits in memory") from None
    except OSError as e:
        raise InputError(f"{prefix}: {e.strerror or e}") from None
    label = f"{fmt.name} ({detail})" if detail else fmt.name
    try:
        P = raw
        if fmt.mesh:
            with np.errstate(invalid="ignore", over="ignore"):
                P = _as_float_array(raw) if len(raw) else np.zeros((0, 3))
            bad = np.flatnonzero(~np.isfinite(P).all(axis=1))
            if len(bad):
                raise InputError(f"non-finite coordinates (NaN or infinity) at vertex {int(bad[0])} of the file"
                                 + (f" and {len(bad) - 1} more" if len(bad) > 1 else ""))
            P = P[meshes.merge_repeats(P)] if len(P) else P
        points = check_points(P)
    except InputError as e:
        raise InputError(f"invalid points in {name!r}: {e}") from None
    return PointFile(points, label, len(raw))


def read_points(path: str | os.PathLike) -> np.ndarray:
    """The validated (n, 3) float64 points of a file in any format of READ_FORMATS; see :func:`load`."""
    return load(path).points


def _fmt(x: float) -> str:
    # repr is the shortest string that parses back to the same double.
    return repr(x)


def _render_text(ext: str, P: np.ndarray) -> str:
    rows = P.tolist()
    if ext == ".csv":
        return "x,y,z\n" + "".join(f"{_fmt(x)},{_fmt(y)},{_fmt(z)}\n" for x, y, z in rows)
    if ext == ".off":
        return f"OFF\n{len(rows)} 0 0\n" + "".join(f"{_fmt(x)} {_fmt(y)} {_fmt(z)}\n" for x, y, z in rows)
    # json uses repr for floats too, so the round trip is exact.
    return json.dumps({"points": rows}, allow_nan=False) + "\n"


def write_points(path: str | os.PathLike, points: ArrayLike, *, check: bool = True) -> None:
    """Write points atomically to a .csv, .npy, .json or .off file (format by extension).

    With ``check`` (the default) the points must pass check_points, so every
    written file reads back; floats are written so the round trip is bit-exact.
    """
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise InputError(f"a points file must be given by its path (str or os.PathLike), got {type(path).__name__}")
    name = os.fsdecode(path)
    ext = _extension(name)
    prefix = f"cannot write points to {name!r}"
    if ext not in FORMATS:
        raise InputError(f"{prefix}: unknown extension {ext or '(none)'!r}; use one of {', '.join(FORMATS)}")
    if check:
        P = check_points(points)
    else:
        P = _as_float_array(points)
        if not np.isfinite(P).all():
            # csv/json/off could not even represent these consistently.
            raise InputError(f"{prefix}: non-finite coordinates")
    directory = os.path.dirname(os.path.abspath(name))
    if not os.path.isdir(directory):
        raise InputError(f"{prefix}: no such directory {directory!r}")
    try:
        with replacing(name, sync=True) as fh:
            if ext == ".npy":
                np.save(fh, P, allow_pickle=False)
            else:
                fh.write(_render_text(ext, P).encode("utf-8"))
    except OSError as e:
        raise InputError(f"{prefix}: {e.strerror or e}") from None
