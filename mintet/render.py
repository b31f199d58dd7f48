"""Pictures of one tetrahedralization (and the bare figure every mintet picture is drawn on).

:func:`show` draws a tetrahedralization like the paper's Figure 4 (hull grey,
internal edges red) and can export it for ParaView; :func:`show_result` does
the same for a result JSON.  :func:`figure` and :func:`save_figure` are the
Agg canvas and the checked save that the suite figures (:mod:`mintet.islands.plots`)
use too.  Nothing here needs Ray or the island model.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

import numpy as np

from mintet.atomic import replacing
from mintet.errors import InputError

__all__ = ["MESH_FORMATS", "figure", "save_figure", "show", "show_result", "oriented", "write_mesh"]


def figure(w: float, h: float):
    """A matplotlib Figure of w x h inches on its own Agg canvas (no pyplot, no global backend, no display)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path) -> None:
    """Save ``fig`` at 120 dpi in the format of ``path``'s extension (png without one), whole or not at all.

    InputError if its folder is missing or matplotlib has no such format.
    """
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise InputError(f"cannot write {str(path)!r}: no such folder {str(path.parent)!r}")
    fmt = path.suffix[1:].lower() or "png"
    formats = fig.canvas.get_supported_filetypes()
    if fmt not in formats:
        raise InputError(f"cannot write {str(path)!r}: no figure format {fmt!r}; use one of .{', .'.join(sorted(formats))}")
    with replacing(path) as fh:
        fig.savefig(fh, format=fmt, dpi=120)


def edges_of(tets: np.ndarray) -> set[tuple[int, int]]:
    """The edges (i < j) of the tets."""
    return {(int(min(a, b)), int(max(a, b))) for t in tets.tolist() for i, a in enumerate(t) for b in t[i + 1:]}


def show(points, tets, path, mesh=None) -> dict:
    """Draw a tetrahedralization like the paper's Figure 4, optionally export it as a mesh.

    The hull wireframe is light grey and the internal edges bold red, so fewer
    internal edges is visibly better; two viewing angles side by side; the
    title gives n, t (tetrahedra) and e (internal edges) and whether the exact
    certificate accepts it (an invalid one is still drawn, for debugging).
    ``mesh``: also write it as a volume mesh (:func:`write_mesh`; .vtu, .vtk, .msh, .xdmf,
    TetGen's .node + .ele).
    Returns {"n", "tetrahedra", "internal_edges", "valid", "reason", "mesh_files"}.
    InputError for invalid points or tets that are not (t, 4) indices into them.
    """
    from mintet.problem import prepare
    from mintet.reference.verify import as_tet_array, verify

    if mesh is not None:
        _mesh_format(mesh)  # a bad extension fails before anything is drawn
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
    files = write_mesh(P, T, mesh) if mesh is not None else []
    return {"n": n, "tetrahedra": t, "internal_edges": e, "valid": bool(verdict), "reason": verdict.reason,
            "mesh_files": files}


#: Mesh formats by extension: meshio's format name and its writer options.  ".msh" is
#: Gmsh 4.1 (binary: meshio's ASCII Gmsh writer garbles numpy 2 integers), not ANSYS,
#: which meshio would guess; XDMF keeps its arrays inline (no .h5 beside it); ".node"
#: or ".ele" writes TetGen's pair of files, nodes and tets numbered from 0.
MESH_FORMATS: dict[str, tuple[str, dict]] = {
    ".vtu": ("vtu", {}),
    ".vtk": ("vtk", {}),
    ".msh": ("gmsh", {}),
    ".xdmf": ("xdmf", {"data_format": "XML"}),
    ".node": ("tetgen", {}),
    ".ele": ("tetgen", {}),
}


def oriented(points, tets) -> np.ndarray:
    """The tets with each row ordered positively: det[p1-p0, p2-p0, p3-p0] > 0 (exact sign).

    That is the node order of a linear tetrahedron in VTK, Gmsh, XDMF and TetGen alike.
    A degenerate tet (sign 0, only in an invalid input) is left as it is.
    """
    from mintet.predicates import orient3d_signs

    P = np.asarray(points, dtype=np.float64)
    T = np.asarray(tets, dtype=np.int64).reshape(-1, 4).copy()
    if len(T):
        neg = orient3d_signs(P, T) < 0
        T[neg, 0], T[neg, 1] = T[neg, 1].copy(), T[neg, 0].copy()
    return T


def _mesh_format(path) -> tuple[str, dict]:
    path = Path(path)
    fmt = MESH_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise InputError(f"unknown mesh format {path.suffix or path.name!r}; choose from: {', '.join(MESH_FORMATS)}")
    if path.parent and not path.parent.exists():
        raise InputError(f"cannot write {str(path)!r}: no such folder {str(path.parent)!r}")
    return fmt


def write_mesh(points, tets, path) -> list[str]:
    """Write the tets as a volume mesh through meshio, in the format of ``path``'s extension; the files written.

    ``.vtu`` / ``.vtk`` (ParaView), ``.msh`` (Gmsh 4.1), ``.xdmf``, or
    ``.node`` / ``.ele`` (TetGen: both files, beside each other).  Cells are
    positively oriented (:func:`oriented`); point data ``point`` and cell
    data ``tet`` hold the 0-based indices of the result JSON, so a viewer can
    label what mintet reports; TetGen's files carry none
    (their columns would be read as attributes and boundary markers), their
    node numbers are the indices.  Each file appears complete or not at all
    (written aside, then renamed).  InputError for another extension or a
    missing folder.
    """
    import meshio

    name, options = _mesh_format(path)
    P = np.asarray(points, dtype=np.float64)
    T = oriented(P, tets)
    path = Path(path)
    if name == "tetgen":
        mesh = meshio.Mesh(P, [("tetra", T)])
        targets = [path.with_suffix(".node"), path.with_suffix(".ele")]
    else:
        # Gmsh stores node and element data as doubles; VTK and XDMF keep integers.
        index = np.float64 if name == "gmsh" else np.int32
        mesh = meshio.Mesh(P, [("tetra", T)], point_data={"point": np.arange(len(P), dtype=index)},
                           cell_data={"tet": [np.arange(len(T), dtype=index)]})
        targets = [path]
    stem = f".{path.stem}.{secrets.token_hex(6)}"
    temps = [t.with_name(stem + t.suffix) for t in targets]
    try:
        meshio.write(temps[0], mesh, file_format=name, **options)
        for tmp, target in zip(temps, targets):
            os.replace(tmp, target)
    finally:
        for tmp in temps:
            tmp.unlink(missing_ok=True)
    return [str(t) for t in targets]


def show_result(result_path, path, mesh=None) -> dict:
    """:func:`show` for a result JSON, reading the points from the JSON itself.

    A result of ``--hull`` is drawn on its corners (computed again, and
    required to be the ones it lists); its mesh holds all the input's points
    (those inside as unused nodes), so that the indices stay the result's.
    """
    from mintet.corners import hull_corners
    from mintet.points import check_points
    from mintet.problem import prepare
    from mintet.results import load_json, read_result

    data = load_json(result_path)
    name = str(result_path)
    if not isinstance(data, dict) or not data.get("points"):
        raise InputError(f"result {name!r} has no 'points' list to draw")
    try:
        P = check_points(np.asarray(data["points"], dtype=np.float64))
        corners = None
        if "corners" in data:
            corners = hull_corners(P)
            if corners.tolist() != data["corners"]:
                raise InputError("its 'corners' are not the corners of its points' hull")
        problem = prepare(P if corners is None else P[corners])
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InputError):
            raise InputError(f"result {name!r}: {exc}") from None
        raise InputError(f"result {name!r}: 'points' is not a list of [x, y, z]") from None
    tets = read_result(result_path, problem, corners, P)
    if corners is None:
        return show(problem.points, tets, path, mesh)
    if mesh is not None:
        _mesh_format(mesh)  # a bad extension fails before anything is drawn
    drawn = show(problem.points, tets, path)
    drawn["mesh_files"] = write_mesh(P, corners[tets], mesh) if mesh is not None else []
    return drawn
