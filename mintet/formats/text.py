"""Readers of the plain-text point formats: CSV, XYZ, OFF, OBJ, mintet and polymake JSON, TOPCOM, TetGen .node.

Each reader takes the file's text and returns the coordinates it states as
a float64 (m, 3) array, unvalidated (NaN, repeats and degeneracy are
:func:`mintet.points.check_points`' business), or raises :class:`Malformed`
with a message naming the line or the point.  A number is a decimal
literal as C's strtod reads it (to the nearest double, as every float
format means it; nothing else, so "1e", "1_0" or "0x1f" are refused).  The
exact formats (TOPCOM, polymake) state rationals: one that no double
equals is refused rather than rounded, since the geometry is decided
exactly on the doubles.
"""

from __future__ import annotations

import json
import re
from fractions import Fraction
from typing import Callable

import numpy as np

__all__ = ["Malformed", "number", "is_number", "read_csv", "read_xyz", "read_off", "read_obj", "read_json", "read_topcom", "read_node"]


class Malformed(Exception):
    """A reader's complaint about the file's content (the caller prepends the file's name)."""


# A decimal literal as C's strtod reads it (no Python extras such as "1_000"), or inf / nan.
_DECIMAL = re.compile(r"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf|infinity|nan)", re.IGNORECASE)
_INTEGER = re.compile(r"[+-]?\d+")
_RATIONAL = re.compile(r"([+-]?\d+)\s*/\s*(\d+)")


def _exact(q: Fraction, what: str) -> float:
    try:
        x = float(q)
    except OverflowError:
        raise Malformed(f"{what} is too large for a double") from None
    if Fraction(x) != q:
        raise Malformed(f"{what} is not exactly a double (mintet decides its geometry on doubles; round it first)")
    return x


def is_number(tok: str) -> bool:
    """Is ``tok`` a decimal literal (including inf and nan)?"""
    return _DECIMAL.fullmatch(tok) is not None


def number(tok: str, what: str) -> float:
    """The double a decimal literal states (inf / nan pass: check_points names them)."""
    tok = tok.strip()
    if _DECIMAL.fullmatch(tok):
        return float(tok)
    raise Malformed(f"{what} {tok[:40]!r} is not a number")


def _row(values: list[str], line_no: int) -> list[float]:
    if len(values) != 3:
        raise Malformed(f"line {line_no} has {len(values)} values, expected 3")
    return [number(v, f"line {line_no}:") for v in values]


def _array(rows: list[list[float]]) -> np.ndarray:
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def _header_and_rows(text: str, split: Callable[[str], list[str]]) -> np.ndarray:
    """Rows of three numbers, one a line (``split`` gives a line's values; none: skipped), after an
    optional first line ``x y z`` (any case)."""
    rows: list[list[float]] = []
    first = True
    for line_no, line in enumerate(text.splitlines(), 1):
        values = split(line)
        if not values:
            continue
        if first:
            first = False
            if [v.lower() for v in values] == ["x", "y", "z"]:
                continue
        rows.append(_row(values, line_no))
    return _array(rows)


def read_csv(text: str) -> np.ndarray:
    """Rows ``x,y,z``; an optional header ``x,y,z``; blank lines skipped."""
    return _header_and_rows(text, lambda line: [v.strip() for v in line.split(",")] if line.strip() else [])


def read_xyz(text: str) -> np.ndarray:
    """Rows ``x y z`` (blanks or commas between), ``#`` comments, an optional header ``x y z``.

    A point cloud's extra columns (colours, normals) are refused by line rather than guessed at.
    """
    return _header_and_rows(text, lambda line: [v for v in re.split(r"[\s,]+", line.split("#", 1)[0].strip()) if v])


def _token_lines(text: str) -> list[tuple[int, list[str]]]:
    """Non-empty lines as (line number, tokens), '#' comments stripped."""
    out = []
    for line_no, line in enumerate(text.splitlines(), 1):
        toks = line.split("#", 1)[0].split()
        if toks:
            out.append((line_no, toks))
    return out


def read_off(text: str) -> np.ndarray:
    """The vertices of an OFF file (any polygon faces; faces are not needed and not read)."""
    lines = _token_lines(text)
    if not lines or lines[0][1][0] != "OFF":
        raise Malformed("missing 'OFF' header line")
    counts_line, counts = lines[0][0], lines[0][1][1:]
    rest = lines[1:]
    if not counts:  # counts usually sit on their own line, but may follow "OFF"
        if not rest:
            raise Malformed("missing the 'vertices faces edges' counts line")
        counts_line, counts = rest[0]
        rest = rest[1:]
    if len(counts) not in (2, 3) or not all(c.isdigit() for c in counts):
        raise Malformed(f"line {counts_line}: expected counts 'vertices faces edges', got {' '.join(counts)!r}")
    nv = int(counts[0])
    if len(rest) < nv:
        raise Malformed(f"header announces {nv} vertices, file has {len(rest)} vertex lines")
    return _array([_row(toks, line_no) for line_no, toks in rest[:nv]])


# Every statement of the OBJ specification (Wavefront's appendix B1).
_OBJ_STATEMENTS = frozenset(
    "v vt vn vp cstype deg bmat step p l f curv curv2 surf parm trim hole scrv sp end con g s mg o bevel "
    "c_interp d_interp lod usemtl mtllib shadow_obj trace_obj ctech stech".split())


def read_obj(text: str) -> np.ndarray:
    """The vertices ('v x y z', with an optional weight w = 1 or an r g b colour) of a Wavefront OBJ file.

    Read here rather than through meshio, whose reader takes Python's float()
    (so "1_0" reads as 10) and skips any line it does not know.  Statements
    other than 'v' are not read, but one the OBJ specification does not have
    is refused: it may be a vertex line gone wrong.
    """
    rows = []
    for line_no, toks in _token_lines(text):
        word = toks[0]
        if word != "v":
            if word not in _OBJ_STATEMENTS:
                raise Malformed(f"line {line_no}: {word[:30]!r} is not an OBJ statement")
            continue
        values = toks[1:]
        if len(values) == 4:
            w = number(values[3], f"line {line_no}: weight")
            if w != 1:
                raise Malformed(f"line {line_no}: vertex weight w = {values[3][:20]}; only w = 1 is supported")
        elif len(values) == 6:  # the common extension 'v x y z r g b'
            for v in values[3:]:
                number(v, f"line {line_no}: colour")
        elif len(values) != 3:
            raise Malformed(f"line {line_no}: a vertex has {len(values)} values, expected x y z")
        rows.append([number(v, f"line {line_no}:") for v in values[:3]])
    return _array(rows)


def read_node(text: str) -> np.ndarray:
    """TetGen's .node: a line 'points 3 attributes markers', then 'index x y z [attributes] [marker]'."""
    lines = _token_lines(text)
    if not lines:
        raise Malformed("empty .node file (expected the line 'points 3 attributes markers')")
    head_no, head = lines[0]
    if len(head) != 4 or not all(_INTEGER.fullmatch(h) and int(h) >= 0 for h in head):
        raise Malformed(f"line {head_no}: expected 'points 3 attributes markers', got {' '.join(head)[:60]!r}")
    n, dim, attrs, markers = map(int, head)
    if dim != 3:
        raise Malformed(f"line {head_no}: the points have dimension {dim}, expected 3")
    if markers > 1:
        raise Malformed(f"line {head_no}: boundary markers must be 0 or 1, got {markers}")
    body = lines[1:]
    if len(body) < n:
        raise Malformed(f"the header announces {n} points, the file has {len(body)} point lines")
    width = 4 + attrs + markers
    rows = []
    for k, (line_no, toks) in enumerate(body[:n]):
        if len(toks) != width:
            raise Malformed(f"line {line_no} has {len(toks)} values, expected {width} (index, x, y, z, "
                            f"{attrs} attributes, {markers} markers)")
        if k == 0:
            base = toks[0]
            if base not in ("0", "1"):
                raise Malformed(f"line {line_no}: the first point's index is {base[:20]!r}, expected 0 or 1")
        if toks[0] != str(k + int(base)):
            raise Malformed(f"line {line_no}: point index {toks[0][:20]!r}, expected {k + int(base)} (consecutive)")
        rows.append(_row(toks[1:4], line_no))
    return _array(rows)


def _fraction(v, what: str) -> Fraction:
    """An exact value: a JSON integer or finite float, or a string p/q, integer or decimal (exactly)."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise Malformed(f"{what}: {json.dumps(v)[:40]} is not a number")
    if isinstance(v, float):
        if v != v or v in (float("inf"), float("-inf")):
            raise Malformed(f"{what}: {v} is not a finite number")
        return Fraction(v)
    if isinstance(v, int):
        return Fraction(v)
    t = v.strip()
    m = _RATIONAL.fullmatch(t)
    if m:
        if int(m.group(2)) == 0:
            raise Malformed(f"{what}: {t[:30]} divides by zero")
        return Fraction(int(m.group(1)), int(m.group(2)))
    if _INTEGER.fullmatch(t):
        return Fraction(int(t))
    if _DECIMAL.fullmatch(t) and t.lower().lstrip("+-") not in ("inf", "infinity", "nan"):
        return Fraction(t)  # the decimal's exact value: _exact refuses it unless a double equals it
    raise Malformed(f"{what}: {t[:40]!r} is not a rational number")


def _json_number(v, what: str) -> float:
    """A coordinate of mintet's JSON: a JSON number (NaN is check_points' to name)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise Malformed(f"{what}: {json.dumps(v)[:40]} is not a number")
    try:
        return float(v)
    except OverflowError:  # a huge JSON integer
        raise Malformed(f"{what}: a coordinate is too large for a double") from None


def _dehomogenize(rows: list[list[Fraction]], what: str) -> np.ndarray:
    """Exact rows (w, x, y, z) -> doubles (x/w, y/w, z/w); w > 0 (w = 0 is a ray, not a point)."""
    out = []
    for i, (w, *xyz) in enumerate(rows):
        if w <= 0:
            raise Malformed(f"{what} {i} has homogenizing coordinate {w}: a ray or a negative weight, not a point")
        out.append([_exact(x / w, f"{what} {i}: coordinate {x / w}") for x in xyz])
    return _array(out)


def _polymake(data: dict) -> np.ndarray:
    key = "VERTICES" if "VERTICES" in data else "POINTS"
    rows = data.get(key)
    if not isinstance(rows, list):
        raise Malformed(f"polymake file without a {key} list")
    exact_rows = []
    for i, r in enumerate(rows):
        if isinstance(r, dict) and set(r) == {"cols"} and i == len(rows) - 1:
            continue  # polymake's trailing {"cols": d} of a matrix: its width
        if not isinstance(r, list):
            raise Malformed(f"polymake {key} row {i} is {json.dumps(r)[:40]} (sparse rows are not supported)")
        if len(r) != 4:
            raise Malformed(f"polymake {key} row {i} has {len(r)} entries, expected 4 (1, x, y, z)")
        exact_rows.append([_fraction(v, f"polymake {key} row {i}") for v in r])
    return _dehomogenize(exact_rows, f"polymake {key} row")


def read_json(text: str) -> np.ndarray:
    """``{"points": [[x, y, z], ...]}`` (a result file too), a bare list of [x, y, z], or a polymake polytope."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise Malformed(f"invalid JSON at line {e.lineno}: {e.msg}") from None
    except RecursionError:
        raise Malformed("invalid JSON: nested too deeply") from None
    if isinstance(data, dict) and "points" not in data and ("VERTICES" in data or "POINTS" in data
                                                            or str(data.get("_type", "")).startswith("polytope::")):
        return _polymake(data)
    pts = data.get("points") if isinstance(data, dict) else data
    if not isinstance(pts, list):
        raise Malformed('expected {"points": [[x, y, z], ...]}, a list of [x, y, z], or a polymake polytope')
    rows = []
    for i, p in enumerate(pts):
        if not isinstance(p, list):
            raise Malformed(f"point {i} is {json.dumps(p)[:40]}, expected [x, y, z]")
        if len(p) != 3:
            raise Malformed(f"point {i} has {len(p)} values, expected 3")
        rows.append([_json_number(v, f"point {i}") for v in p])
    return _array(rows)


def read_topcom(text: str) -> np.ndarray:
    """TOPCOM's point configuration: ``[[x, y, z, w], ...]`` (homogeneous, w > 0), integers or p/q.

    Whatever follows the closing bracket of the point list (TOPCOM's symmetry
    generators, a seed triangulation) is not read.
    """
    s = text.lstrip()
    if not s.startswith("["):
        raise Malformed("a TOPCOM point configuration starts with '[' (a list of [x, y, z, 1] rows)")
    depth, end = 0, -1
    for i, ch in enumerate(s):
        if ch == "[":
            depth += 1
            if depth > 2:
                raise Malformed("a TOPCOM point configuration nests lists only two deep")
        elif ch == "]":
            depth -= 1
            if depth == 0:
                end = i
                break
    if end < 0:
        raise Malformed("the point list is not closed (truncated?)")
    inner = s[1:end].strip()
    rows: list[list[Fraction]] = []
    if inner:
        if not (inner.startswith("[") and inner.endswith("]")):
            raise Malformed("expected rows [x, y, z, 1] inside the outer brackets")
        for i, body in enumerate(re.split(r"\]\s*,\s*\[", inner[1:-1])):
            if "[" in body or "]" in body:
                raise Malformed(f"row {i}: expected [x, y, z, 1], rows separated by commas")
            toks = [t for t in body.split(",")]
            if len(toks) != 4:
                raise Malformed(f"row {i} has {len(toks)} entries, expected 4 (x, y, z and the homogenizing 1)")
            rows.append([_fraction(t, f"row {i}") for t in toks])
    return _dehomogenize([[r[3], r[0], r[1], r[2]] for r in rows], "row")
