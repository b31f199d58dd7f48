"""Result files: the JSON of DESIGN.md, written atomically, read back with checks."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError
from .problem import Problem
from .reference.tetra import Tetrahedralization
from .reference.verify import as_tet_array

__all__ = ["result_dict", "write_json", "load_json", "read_result", "read_result_file"]


def result_dict(T: Tetrahedralization, method: str, seed=None, **extra) -> dict:
    """The result JSON object: points, tets (0-based), counts, method, seed and extras."""
    out = {
        "points": T.problem.points.tolist(),
        "tets": T.tet_array().tolist(),
        "tetrahedra": T.tetrahedra,
        "internal_edges": T.internal_edges,
        "method": method,
        "seed": seed,
    }
    out.update(extra)
    return out


def write_json(path, obj, compact: bool = False) -> None:
    """Write JSON atomically (temporary file in the same folder, then rename).

    ``compact``: no indentation (a certificate at n = 100 lists ~160k triangle
    rows; indented, each takes five lines).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(obj, f, indent=None if compact else 1, separators=(",", ":") if compact else None)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_json(path):
    """A result file's JSON object; InputError (one line) if it cannot be read or parsed."""
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as exc:
        raise InputError(f"cannot read result {str(path)!r}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"cannot read result {str(path)!r}: not valid JSON ({exc.msg} at line {exc.lineno})") from None


def read_result(path, problem: Problem) -> np.ndarray:
    """The tets of a result JSON as a (t, 4) array, checked against ``problem``'s points."""
    return read_result_file(path, problem)[0]


def read_result_file(path, problem: Problem) -> tuple[np.ndarray, dict]:
    """:func:`read_result`'s tets and the whole JSON object (e.g. its ``certificate``)."""
    data = load_json(path)
    if not isinstance(data, dict) or "tets" not in data:
        raise InputError(f"result {str(path)!r} has no 'tets' list")
    if "points" in data:
        try:
            pts = np.asarray(data["points"], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"result {str(path)!r}: 'points' is not a list of [x, y, z]") from None
        if pts.shape != problem.points.shape or not np.array_equal(pts, problem.points):
            raise InputError(f"result {str(path)!r} was computed for different points than the ones given")
    try:
        tets = as_tet_array(data["tets"])
    except (TypeError, ValueError) as exc:
        raise InputError(f"result {str(path)!r}: {exc}") from None
    if len(tets) == 0:
        raise InputError(f"result {str(path)!r}: 'tets' is empty")
    if tets.min() < 0 or tets.max() >= problem.n:
        raise InputError(f"result {str(path)!r}: a tet refers to a point index outside 0..{problem.n - 1}")
    return tets, data
