"""Result files: the result JSON (README "Commands"), written atomically, read back with checks.

Every result carries ``mintet_version`` and ``points_sha256``: the SHA-256
(hex) of its ``points`` as an n x 3 array of little-endian IEEE-754 doubles,
row by row (x, y, z of point 0, then point 1, ...), i.e. of
``numpy.asarray(points, "<f8").tobytes()``; a result of ``--hull`` also
lists ``corners``, the indices of the points its tets use.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import cache
from pathlib import Path

import numpy as np

from .atomic import replacing
from .errors import InputError
from .problem import Problem
from .reference.tetra import Tetrahedralization
from .reference.verify import as_tet_array

__all__ = ["result_dict", "points_sha256", "mintet_version", "prepare_output", "write_json", "load_json",
           "read_result", "read_result_file"]


@cache
def mintet_version() -> str:
    """The installed package's version ("unknown" when mintet runs from a tree that is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mintet")
    except PackageNotFoundError:
        return "unknown"


def points_sha256(points: "np.typing.ArrayLike") -> str:
    """SHA-256 (hex) of the points as n x 3 little-endian doubles, row by row: the result's ``points_sha256``."""
    return hashlib.sha256(np.ascontiguousarray(points, dtype="<f8").tobytes()).hexdigest()


def result_dict(T: Tetrahedralization, method: str, seed=None, *, corners=None, points=None, **extra) -> dict:
    """The result JSON object: points, their hash, tets (0-based), counts, method, seed, version and extras.

    ``corners`` (with ``points``, the input's points): T was computed on
    ``points[corners]`` (``--hull``); the result then holds the input's points
    and its tets the input's indices.
    """
    P, tets = T.problem.points, T.tet_array()
    if corners is not None:
        P, tets = np.asarray(points, dtype=np.float64), np.asarray(corners, dtype=np.int64)[tets]
    out = {
        "points": P.tolist(),
        "points_sha256": points_sha256(P),
        "tets": tets.tolist(),
        "tetrahedra": T.tetrahedra,
        "internal_edges": T.internal_edges,
        "method": method,
        "seed": seed,
        "mintet_version": mintet_version(),
    }
    if corners is not None:
        out["corners"] = np.asarray(corners).tolist()
    out.update(extra)
    return out


def prepare_output(path) -> None:
    """Make the folder a result file will be written to, or say now why it cannot be (InputError).

    A command calls it before its search, so that a long run does not end
    unable to write what it found.
    """
    path = Path(path)
    folder = path.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        blocker = next(p for p in (folder, *folder.parents) if p.exists())
        raise InputError(f"cannot write result {str(path)!r}: {str(blocker)!r} is a file, not a folder") from None
    except OSError as exc:
        raise InputError(f"cannot write result {str(path)!r}: {exc.strerror or exc}") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"cannot write result {str(path)!r}: the folder {str(folder)!r} is not writable")


def write_json(path, obj, compact: bool = False) -> None:
    """Write JSON atomically (temporary file in the same folder, then rename); the folder must exist
    (:func:`prepare_output` makes it).

    ``compact``: no indentation (a certificate at n = 100 lists ~160k triangle
    rows; indented, each takes five lines).
    """
    path = Path(path)
    with replacing(path, "w") as f:
        json.dump(obj, f, indent=None if compact else 1, separators=(",", ":") if compact else None)
        f.write("\n")


def load_json(path):
    """A result file's JSON object; InputError (one line) if it cannot be read or parsed."""
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as exc:
        raise InputError(f"cannot read result {str(path)!r}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"cannot read result {str(path)!r}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except UnicodeDecodeError:  # a points file or an image given where the result goes, say
        raise InputError(f"cannot read result {str(path)!r}: not a UTF-8 text file (a JSON result expected)") from None
    except RecursionError:
        raise InputError(f"cannot read result {str(path)!r}: not valid JSON (nested too deeply)") from None


def read_result(path, problem: Problem, corners=None, points=None) -> np.ndarray:
    """The tets of a result JSON as a (t, 4) array, checked against ``problem``'s points."""
    return read_result_file(path, problem, corners, points)[0]


def read_result_file(path, problem: Problem, corners=None, points=None) -> tuple[np.ndarray, dict]:
    """:func:`read_result`'s tets and the whole JSON object (e.g. its ``certificate``).

    ``corners`` (with ``points``, the input's points; ``--hull``): ``problem``
    holds ``points[corners]``; the result's points must be the input's, its
    tets use only corners, and the tets returned index ``problem``'s points.
    """
    name = str(path)
    data = load_json(path)
    if not isinstance(data, dict) or "tets" not in data:
        raise InputError(f"result {name!r} has no 'tets' list")
    given = problem.points if corners is None else np.asarray(points, dtype=np.float64)
    if "points" in data:
        try:
            pts = np.asarray(data["points"], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"result {name!r}: 'points' is not a list of [x, y, z]") from None
        if pts.shape != given.shape or not np.array_equal(pts, given):
            raise InputError(f"result {name!r} was computed for different points than the ones given")
        digest = data.get("points_sha256")
        if digest is not None and digest != points_sha256(pts):
            raise InputError(f"result {name!r}: 'points_sha256' is not the hash of its points (the file was altered)")
    try:
        tets = as_tet_array(data["tets"])
    except (TypeError, ValueError) as exc:
        raise InputError(f"result {name!r}: {exc}") from None
    if len(tets) == 0:
        raise InputError(f"result {name!r}: 'tets' is empty")
    if tets.min() < 0 or tets.max() >= len(given):
        raise InputError(f"result {name!r}: a tet refers to a point index outside 0..{len(given) - 1}")
    if corners is not None:
        slot = np.full(len(given), -1, dtype=np.int64)
        slot[np.asarray(corners, dtype=np.int64)] = np.arange(len(corners))
        tets = slot[tets]
        if (tets < 0).any():
            k = int(np.asarray(data["tets"]).ravel()[np.flatnonzero(tets.ravel() < 0)[0]])
            raise InputError(f"result {name!r}: a tet uses point {k}, which is not a corner of the points' hull")
    return tets, data
