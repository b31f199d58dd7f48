"""Pictures of one tetrahedralization (and the bare figure every mintet picture is drawn on).

:func:`show` draws a tetrahedralization like the paper's Figure 4 (hull grey,
internal edges red) and can export it for ParaView; :func:`show_result` does
the same for a result JSON.  :func:`figure` and :func:`save_figure` are the
Agg canvas and the checked save that the suite figures (:mod:`islands.plots`)
use too.  Nothing here needs Ray or the island model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from mintet.errors import InputError

__all__ = ["figure", "save_figure", "show", "show_result", "write_vtu"]


def figure(w: float, h: float):
    """A matplotlib Figure of w x h inches on its own Agg canvas (no pyplot, no global backend, no display)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path) -> None:
    """Save ``fig`` at 120 dpi in the format of ``path``'s extension (InputError if its folder is missing)."""
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise InputError(f"cannot write {str(path)!r}: no such folder {str(path.parent)!r}")
    fig.savefig(path, dpi=120)


def edges_of(tets: np.ndarray) -> set[tuple[int, int]]:
    return {(int(min(a, b)), int(max(a, b))) for t in tets.tolist() for i, a in enumerate(t) for b in t[i + 1:]}


def show(points, tets, path, vtu=None) -> dict:
    """Draw a tetrahedralization like the paper's Figure 4, optionally export it as VTU.

    The hull wireframe is light grey and the internal edges bold red, so fewer
    internal edges is visibly better; two viewing angles side by side; the
    title gives n, t (tetrahedra) and e (internal edges) and whether the exact
    certificate accepts it (an invalid one is still drawn, for debugging).
    ``vtu``: also write a VTK XML unstructured grid (:func:`write_vtu`).
    Returns {"n", "tetrahedra", "internal_edges", "valid", "reason"}.
    InputError for invalid points or tets that are not (t, 4) indices into them.
    """
    from mintet.problem import prepare
    from mintet.tetra import as_tet_array, verify

    problem = prepare(np.asarray(points, dtype=np.float64))
    P = problem.points
    try:
        T = as_tet_array(tets)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if len(T) and (T.min() < 0 or T.max() >= problem.n):
        raise InputError(f"a tet refers to a point index outside 0..{problem.n - 1}")
    verdict = verify(problem, T)
    hull_edges = {(int(min(a, b)), int(max(a, b))) for f in problem.hull.facets.tolist() for a, b in ((f[0], f[1]), (f[1], f[2]), (f[0], f[2]))}
    internal = sorted(edges_of(T) - hull_edges)
    n, t, e = problem.n, len(T), len(internal)

    fig = figure(11, 5.4)
    for k, (elev, azim) in enumerate(((22, -60), (-18, 35))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        for a, b in sorted(hull_edges):
            ax.plot(*P[[a, b]].T, color="0.75", lw=0.8)
        for a, b in internal:
            ax.plot(*P[[a, b]].T, color="#d62728", lw=2.6)
        ax.scatter(*P.T, color="black", s=10, depthshade=False)
        ax.view_init(elev=elev, azim=azim)
        ax.set_box_aspect(np.ptp(P, axis=0) + 1e-12)
        ax.set_axis_off()
    status = "verified" if verdict else f"INVALID: {verdict.reason}"
    fig.suptitle(f"n = {n} points: t = {t} tetrahedra, e = {e} internal edges (red; hull edges grey) — {status}")
    save_figure(fig, path)
    if vtu is not None:
        write_vtu(P, T, vtu)
    return {"n": n, "tetrahedra": t, "internal_edges": e, "valid": bool(verdict), "reason": verdict.reason}


def write_vtu(points, tets, path) -> None:
    """Write a VTK XML UnstructuredGrid (ASCII) of the tets: cell type 10 (VTK_TETRA).

    Cells are oriented positively (VTK's convention: det[p1-p0, p2-p0, p3-p0]
    > 0, by the exact orientation test), with cell data ``tet`` (index) and
    point data ``point`` (index), so ParaView can label and colour them.
    """
    from mintet.predicates import orient3d_signs

    P = np.asarray(points, dtype=np.float64)
    T = np.asarray(tets, dtype=np.int64).reshape(-1, 4).copy()
    if len(T):
        neg = orient3d_signs(P, T) < 0
        T[neg, 0], T[neg, 1] = T[neg, 1].copy(), T[neg, 0].copy()

    def array(parent, typ, name, values, comps=None):
        attrs = {"type": typ, "Name": name, "format": "ascii"}
        if comps:
            attrs["NumberOfComponents"] = str(comps)
        el = ET.SubElement(parent, "DataArray", attrs)
        el.text = "\n" + values + "\n"
        return el

    root = ET.Element("VTKFile", {"type": "UnstructuredGrid", "version": "1.0", "byte_order": "LittleEndian", "header_type": "UInt64"})
    grid = ET.SubElement(root, "UnstructuredGrid")
    piece = ET.SubElement(grid, "Piece", {"NumberOfPoints": str(len(P)), "NumberOfCells": str(len(T))})
    pts = ET.SubElement(piece, "Points")
    array(pts, "Float64", "Points", "\n".join(" ".join(repr(float(x)) for x in p) for p in P.tolist()), 3)
    cells = ET.SubElement(piece, "Cells")
    array(cells, "Int64", "connectivity", "\n".join(" ".join(map(str, t)) for t in T.tolist()))
    array(cells, "Int64", "offsets", " ".join(str(4 * (i + 1)) for i in range(len(T))))
    array(cells, "UInt8", "types", " ".join(["10"] * len(T)))
    cd = ET.SubElement(piece, "CellData", {"Scalars": "tet"})
    array(cd, "Int32", "tet", " ".join(map(str, range(len(T)))))
    pd_ = ET.SubElement(piece, "PointData", {"Scalars": "point"})
    array(pd_, "Int32", "point", " ".join(map(str, range(len(P)))))
    ET.indent(root)
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise InputError(f"cannot write {str(path)!r}: no such folder {str(path.parent)!r}")
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def show_result(result_path, path, vtu=None) -> dict:
    """:func:`show` for a result JSON, reading the points from the JSON itself."""
    from mintet.problem import prepare
    from mintet.results import load_json, read_result

    data = load_json(result_path)
    if not isinstance(data, dict) or not data.get("points"):
        raise InputError(f"result {str(result_path)!r} has no 'points' list to draw")
    try:
        problem = prepare(np.asarray(data["points"], dtype=np.float64))
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise InputError(f"result {str(result_path)!r}: {exc}") from None
        raise InputError(f"result {str(result_path)!r}: 'points' is not a list of [x, y, z]") from None
    tets = read_result(result_path, problem)
    return show(problem.points, tets, path, vtu)
