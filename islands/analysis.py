"""The paper's table and figures, rebuilt from a suite run's Parquet results.

Everything here is a function over the DataFrames of :mod:`islands.store`
(``read_runs`` / ``read_generations``); the ``*_dir`` helpers read a folder
first.  No click: ``cli/analysis.py`` parses, calls one function, prints.

Units.  The stored ``best`` is always internal edges e.  A table can be shown
in edges or in tetrahedra, t = e + n - 3 (DESIGN.md "Facts"), and its title
says which.  The paper's published table is internal edges (its caption says
tetrahedra; its n = 10 values are below the minimum n - 3 = 7 tetrahedra), so
its values are converted like ours.

Baselines.  A baseline run stores both figures: ``baseline_one`` (one draw:
one random peeling, the x-ordered peeling, the max-degree pulling) and
``baseline_best`` (the best chromosome of a GA-sized initial population).
``baseline="suite"`` (the default) shows whatever each method's ``report``
setting put in ``best`` -- in paper-table the reading of DESIGN.md: RP the best
of the population, OP and pulling one draw; ``"best"`` the best of the
population everywhere, ``"one"`` one draw everywhere.
The other figure is always shown on its own row, and the title names the
convention.

Optimum.  A point set's optimum is known when the suite declares it (the
``optimum`` column: stacked 0, bi-umbrella 1) or an ``exact`` run on it has a
*proven* result: status ``ok`` and nothing in the row saying otherwise (a
``proven`` column that is false, or a ``best_from`` other than
``search``/``optimal``/``proven``, e.g. a time-limited incumbent).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from mintet.errors import InputError

__all__ = [
    "PAPER_TABLE",
    "PAPER_COLUMNS",
    "OUR_COLUMNS",
    "UNITS",
    "BASELINE_CONVENTIONS",
    "load_runs",
    "load_generations",
    "known_optima",
    "paper_table",
    "method_table",
    "table",
    "is_paper_layout",
    "is_fig2_layout",
    "title",
    "render",
    "verify_runs",
    "plot_convergence",
    "plot_fig2",
    "plot",
    "show",
    "show_result",
    "write_vtu",
]

# ---------------------------------------------------------------------------
# the paper
# ---------------------------------------------------------------------------

#: The paper's method columns, in its order: (our method name, column label).
PAPER_COLUMNS: tuple[tuple[str, str], ...] = (
    ("rp", "RP"),
    ("ga_rp_random", "GA_RP random"),
    ("ga_rp_ranking", "GA_RP ranking"),
    ("op", "OP"),
    ("ga_op_random", "GA_OP random"),
    ("pulling", "pulling"),
    ("ga_pulling_random", "GA_pulling random"),
)
#: Our extra columns (the optimum column comes last, from ``exact`` runs / declared optima).
OUR_COLUMNS: tuple[tuple[str, str], ...] = (("islands", "islands"), ("local_search", "local search"))
OPTIMUM = "optimum"

#: Chen, Hsieh and Wang's published table, mean over 10 sphere sets per n.
#: The values are INTERNAL EDGES although the caption says tetrahedra
#: (DESIGN.md "Facts").  Order as PAPER_COLUMNS.
PAPER_TABLE: dict[int, tuple[float, ...]] = {
    10: (4.1, 2.5, 2.5, 7.2, 2.5, 2.8, 2.5),
    15: (12.1, 6.8, 6.7, 18.3, 7.0, 7.1, 6.8),
    20: (21.7, 11.2, 10.5, 34.1, 11.6, 11.5, 11.0),
    30: (44.0, 22.4, 20.7, 66.7, 23.0, 20.7, 20.4),
}

UNITS: dict[str, str] = {"edges": "internal edges (e)", "tets": "tetrahedra (t = e + n - 3)"}
BASELINE_CONVENTIONS: dict[str, str] = {
    "best": "the best chromosome of a GA-sized initial population (baseline_best)",
    "one": "one draw (baseline_one: one random peeling, the x-ordered peeling, the max-degree pulling)",
    "suite": "each method's own `report` setting (the stored best)",
}
# The label of the row that holds the baseline figure the main row does not show.
_OTHER_ROW = {"best": "one draw", "one": "best of population", "suite": "other figure"}

ROW_OURS = "ours"
ROW_PAPER = "paper"
ROW_OPT = "= optimum"
ROW_WTL = "W/T/L vs pulling"
ROW_MEAN = "mean"

_RUNS_NEEDED = ("suite", "job_id", "instance_id", "kind", "n", "method", "method_kind", "status", "best")
_GENS_NEEDED = ("job_id", "n", "method", "island", "generation", "best", "mean")
_PROVEN_FROM = (None, "search", "optimal", "proven")


# ---------------------------------------------------------------------------
# reading and small helpers
# ---------------------------------------------------------------------------


def load_runs(out_dir) -> pd.DataFrame:
    """The runs of a suite run folder (InputError, one line: no runs, corrupt part, wrong columns)."""
    from .store import read_runs

    return _checked(read_runs(out_dir), _RUNS_NEEDED, f"runs in {str(out_dir)!r}")


def load_generations(out_dir) -> pd.DataFrame:
    """The generation rows of a suite run folder (same errors as :func:`load_runs`)."""
    from .store import read_generations

    return _checked(read_generations(out_dir), _GENS_NEEDED, f"generations in {str(out_dir)!r}")


def _checked(df: pd.DataFrame, needed: Sequence[str], what: str) -> pd.DataFrame:
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise InputError(f"{what} lack the columns {', '.join(missing)}: not a mintet suite run layout")
    return df


def _suite_name(runs: pd.DataFrame) -> str:
    if len(runs) == 0:
        raise InputError("no runs to tabulate")
    names = sorted({str(s) for s in runs["suite"].dropna().unique()})
    if len(names) != 1:
        # Sets and seeds of two suites are not comparable: refuse rather than average them.
        raise InputError(f"the runs mix several suites ({', '.join(names) or 'none'}); tabulate one suite run folder at a time")
    return names[0]


def _params(row_params) -> dict:
    if isinstance(row_params, dict):
        return row_params
    try:
        return json.loads(row_params) if isinstance(row_params, str) else {}
    except json.JSONDecodeError:
        return {}


def _num(v) -> float:
    """A nullable cell as float (NaN for null)."""
    if v is None or v is pd.NA:
        return math.nan
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _ok(runs: pd.DataFrame) -> pd.DataFrame:
    return runs[runs["status"].astype(str) == "ok"]


def _fmt(v) -> str:
    """A cell for display: up to 2 decimals without trailing zeros; blanks as ''."""
    if v is None or v is pd.NA:
        return ""
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return ""
        s = f"{float(v):.2f}".rstrip("0").rstrip(".")
        return "0" if s == "-0" else s
    return str(v)


def _proven_exact(runs: pd.DataFrame) -> pd.DataFrame:
    """The exact rows whose result is a proven optimum (see the module docstring)."""
    ex = _ok(runs)
    ex = ex[ex["method_kind"].astype(str) == "exact"]
    if len(ex) == 0:
        return ex
    keep = np.ones(len(ex), dtype=bool)
    if "proven" in ex.columns:
        keep &= ex["proven"].fillna(True).astype(bool).to_numpy()
    if "best_from" in ex.columns:
        keep &= np.array([(None if pd.isna(b) else str(b)) in _PROVEN_FROM for b in ex["best_from"]])
    keep &= ex["best"].notna().to_numpy()
    return ex[keep]


def known_optima(runs: pd.DataFrame) -> dict[str, int]:
    """instance_id -> optimum (internal edges), where the suite declares it or an exact run proved it.

    A declared optimum wins over a proven one; :func:`verify_runs` reports a
    disagreement between the two.
    """
    out: dict[str, int] = {}
    for iid, b in _proven_exact(runs).groupby("instance_id")["best"]:
        out[str(iid)] = int(b.min())
    if "optimum" in runs.columns:
        for iid, o in zip(runs["instance_id"], runs["optimum"]):
            if not pd.isna(o):
                out[str(iid)] = int(o)
    return out


def _values(runs: pd.DataFrame, baseline: str) -> pd.DataFrame:
    """One row per ok run: instance, method, ``value`` (edges, per the convention) and ``other``.

    ``other`` is the baseline figure the convention does not show (NaN for
    non-baseline methods).
    """
    if baseline not in BASELINE_CONVENTIONS:
        raise InputError(f"unknown baseline convention {baseline!r}; choose from: {', '.join(BASELINE_CONVENTIONS)}")
    ok = _ok(runs)
    rows = []
    for r in ok.itertuples(index=False):
        d = r._asdict()
        best = _num(d.get("best"))
        one, pop = _num(d.get("baseline_one")), _num(d.get("baseline_best"))
        value, other = best, math.nan
        if str(d["method_kind"]) == "baseline":
            if baseline == "best":
                value, other = (pop if not math.isnan(pop) else best), one
            elif baseline == "one":
                value, other = (one if not math.isnan(one) else best), pop
            else:
                src = d.get("best_from")
                other = one if src == "baseline_best" else pop
        rows.append(
            dict(instance_id=str(d["instance_id"]), kind=str(d["kind"]), n=int(d["n"]), method=str(d["method"]),
                 method_kind=str(d["method_kind"]), value=value, other=other)
        )
    cols = ["instance_id", "kind", "n", "method", "method_kind", "value", "other"]
    v = pd.DataFrame(rows, columns=cols)
    if len(v):
        # Repeated runs of one (set, method) count once per set: a set is the unit of the paper's mean.
        v = v.groupby(["instance_id", "kind", "n", "method", "method_kind"], as_index=False, sort=False)[["value", "other"]].mean()
    return v


def _shift(unit: str, n: int) -> int:
    if unit not in UNITS:
        raise InputError(f"unknown unit {unit!r}; choose from: {', '.join(UNITS)}")
    return 0 if unit == "edges" else n - 3


def _failed_note(runs: pd.DataFrame) -> list[str]:
    failed = runs[runs["status"].astype(str) != "ok"]
    if not len(failed):
        return []
    first = failed.iloc[0]
    err = first.get("error") if "error" in failed.columns else None
    return [f"{len(failed)} failed run(s) are left out of the means (first: {first['job_id']}: {err})"]


# ---------------------------------------------------------------------------
# tables
# ---------------------------------------------------------------------------


def _hits(vals: pd.Series, iids: pd.Series, optima: dict[str, int]) -> str | None:
    pairs = [(v, optima[i]) for v, i in zip(vals, iids) if i in optima and not math.isnan(v)]
    if not pairs:
        return None
    return f"{sum(1 for v, o in pairs if v == o)}/{len(pairs)}"


def _wtl_counts(col: pd.Series, ref: pd.Series) -> tuple[int, int, int] | None:
    both = pd.concat([col, ref], axis=1, keys=["a", "b"]).dropna()
    if not len(both):
        return None
    a, b = both["a"].to_numpy(), both["b"].to_numpy()
    return int((a < b).sum()), int((a == b).sum()), int((a > b).sum())


def paper_table(runs: pd.DataFrame, unit: str = "edges", baseline: str = "suite") -> pd.DataFrame:
    """The paper's result table from our runs, beside the paper's published values.

    Rows: a MultiIndex (n, row) for every n present (ascending), with rows
    ``"ours"`` (mean over the sets, status ok only), ``"paper"`` (the published
    value, converted to ``unit``; only for the paper's n), the other baseline
    figure (``"one draw"`` / ``"best of population"`` / ``"other figure"``,
    baseline columns only), ``"= optimum"`` (``"k/m"``: sets where the
    column equals the known optimum, of the m sets with a known optimum; only
    when some optimum is known) and ``"W/T/L vs pulling"`` (``"w/t/l"``: sets
    where the column has fewer / as many / more internal edges than pulling on
    the same point set; search columns only).  An ``n = "all"`` block totals
    the two count rows.  Columns: ``sets`` (point sets at n), the paper's seven
    in its order, then islands, local search, any other method, and
    ``optimum`` (mean known optimum, when known for every set at n).

    ``unit``: "edges" or "tets" (adds n - 3 to every value, paper's included).
    ``baseline``: see :data:`BASELINE_CONVENTIONS`.  Metadata for
    :func:`render` is in ``.attrs`` (suite, unit, baseline, layout, notes).
    Raises InputError for an empty frame, mixed suites or missing columns.
    """
    _checked(runs, _RUNS_NEEDED, "runs")
    suite = _suite_name(runs)
    vals = _values(runs, baseline)
    optima = known_optima(runs)
    labels = dict(PAPER_COLUMNS + OUR_COLUMNS)
    search = vals[vals["method_kind"] != "exact"]
    extra = [m for m in dict.fromkeys(search["method"]) if m not in labels]
    methods = [m for m, _ in PAPER_COLUMNS + OUR_COLUMNS] + extra
    col_of = {m: labels.get(m, m) for m in methods}
    columns = ["sets"] + [col_of[m] for m in methods] + [OPTIMUM]
    baseline_methods = set(search.loc[search["method_kind"] == "baseline", "method"])
    search_methods = [m for m in methods if m not in baseline_methods and m in set(search["method"])]
    other_row = _OTHER_ROW[baseline]

    index: list[tuple] = []
    data: list[list] = []
    totals_opt: dict[str, list[int]] = {}
    totals_wtl: dict[str, list[int]] = {}
    ns = sorted({int(n) for n in runs["n"].dropna()})
    for n in ns:
        sh = _shift(unit, n)
        at = search[search["n"] == n]
        sets_at = sorted({str(i) for i in runs.loc[runs["n"] == n, "instance_id"]})
        by = {m: g.set_index("instance_id") for m, g in at.groupby("method")}
        ours = {c: None for c in columns}
        ours["sets"] = len(sets_at)
        other = dict.fromkeys(columns)
        opt_row = dict.fromkeys(columns)
        wtl_row = dict.fromkeys(columns)
        for m in methods:
            c = col_of[m]
            g = by.get(m)
            if g is None or not len(g):
                continue
            ours[c] = float(g["value"].mean()) + sh
            if m in baseline_methods:
                other[c] = float(g["other"].mean()) + sh if g["other"].notna().any() else None
            h = _hits(g["value"], pd.Series(g.index), optima)
            if h is not None:
                opt_row[c] = h
                k, mm = map(int, h.split("/"))
                t = totals_opt.setdefault(c, [0, 0])
                t[0] += k
                t[1] += mm
            if m in search_methods and m != "pulling" and "pulling" in by:
                w = _wtl_counts(g["value"], by["pulling"]["value"])
                if w is not None:
                    wtl_row[c] = "/".join(map(str, w))
                    t = totals_wtl.setdefault(c, [0, 0, 0])
                    for i in range(3):
                        t[i] += w[i]
        known = [optima[i] for i in sets_at if i in optima]
        if known and len(known) == len(sets_at):
            ours[OPTIMUM] = float(np.mean(known)) + sh
        h = f"{len(known)}/{len(sets_at)}" if known else None
        opt_row[OPTIMUM] = h
        if known:
            t = totals_opt.setdefault(OPTIMUM, [0, 0])
            t[0] += len(known)
            t[1] += len(sets_at)
        index.append((n, ROW_OURS))
        data.append([ours[c] for c in columns])
        if n in PAPER_TABLE:
            paper = dict.fromkeys(columns)
            for (m, c), v in zip(PAPER_COLUMNS, PAPER_TABLE[n]):
                paper[c] = v + sh
            index.append((n, ROW_PAPER))
            data.append([paper[c] for c in columns])
        if any(other[c] is not None for c in columns):
            index.append((n, other_row))
            data.append([other[c] for c in columns])
        if any(opt_row[c] is not None for c in columns):
            index.append((n, ROW_OPT))
            data.append([opt_row[c] for c in columns])
        if any(wtl_row[c] is not None for c in columns):
            index.append((n, ROW_WTL))
            data.append([wtl_row[c] for c in columns])
    if totals_opt:
        index.append(("all", ROW_OPT))
        data.append([f"{totals_opt[c][0]}/{totals_opt[c][1]}" if c in totals_opt else None for c in columns])
    if totals_wtl:
        index.append(("all", ROW_WTL))
        data.append(["/".join(map(str, totals_wtl[c])) if c in totals_wtl else None for c in columns])

    table = pd.DataFrame(data, index=pd.MultiIndex.from_tuples(index, names=["n", "row"]), columns=columns, dtype=object)
    notes = []
    shown = [c for c in (col_of[m] for m in ("rp", "op", "pulling")) if c in columns]
    notes.append(f"Baseline columns ({', '.join(shown)}) show {BASELINE_CONVENTIONS[baseline]}; "
                 f"row '{other_row}' gives the other figure.")
    if baseline == "suite" and "best_from" in runs.columns:
        src = {str(m): str(s) for m, s in zip(runs["method"], runs["best_from"]) if str(m) in baseline_methods and not pd.isna(s)}
        notes.append("Stored figures: " + ", ".join(f"{col_of.get(m, m)} = {s}" for m, s in src.items()) + ".")
    notes.append("Row 'paper': Chen, Hsieh and Wang's published means (internal edges, though their caption says "
                 "tetrahedra" + ("; converted with t = e + n - 3" if unit == "tets" else "") + ").")
    if totals_wtl:
        notes.append("W/T/L: point sets where the column has fewer / as many / more internal edges than pulling on the "
                     "same set; the paper claims the GA is never worse (no losses).")
    if totals_opt:
        notes.append("= optimum: sets where the column reaches the known optimum (declared by the suite or proven by exact) "
                     "/ sets with a known optimum; in the optimum column, sets with a known optimum / sets.")
    notes += _failed_note(runs)
    table.attrs.update(suite=suite, unit=unit, baseline=baseline, layout="paper", notes=notes)
    return table


def method_table(runs: pd.DataFrame, unit: str = "edges", baseline: str = "suite") -> pd.DataFrame:
    """A table for any suite: rows (kind, n, row), columns = methods in job order.

    Row ``"mean"``: mean over the sets (status ok) of each method's value;
    row ``"= optimum"`` (``"k/m"``) where an optimum is known for some set.
    Columns: ``sets``, the methods (exact runs included under their own name)
    and ``optimum`` (mean known optimum when known for every set of the row).
    ``unit`` and ``baseline`` as in :func:`paper_table`.
    """
    _checked(runs, _RUNS_NEEDED, "runs")
    suite = _suite_name(runs)
    vals = _values(runs, baseline)
    optima = known_optima(runs)
    order = runs.sort_values("job_index") if "job_index" in runs.columns else runs
    methods = list(dict.fromkeys(str(m) for m in order["method"]))
    columns = ["sets"] + methods + [OPTIMUM]
    kinds = list(dict.fromkeys(str(k) for k in order["kind"]))
    index: list[tuple] = []
    data: list[list] = []
    for kind in kinds:
        for n in sorted({int(n) for n in runs.loc[runs["kind"].astype(str) == kind, "n"].dropna()}):
            sh = _shift(unit, n)
            sel = (runs["kind"].astype(str) == kind) & (runs["n"] == n)
            sets_at = sorted({str(i) for i in runs.loc[sel, "instance_id"]})
            at = vals[(vals["kind"] == kind) & (vals["n"] == n)]
            mean = dict.fromkeys(columns)
            mean["sets"] = len(sets_at)
            hits = dict.fromkeys(columns)
            for m, g in at.groupby("method"):
                mean[m] = float(g["value"].mean()) + sh
                hits[m] = _hits(g["value"], g["instance_id"], optima)
            known = [optima[i] for i in sets_at if i in optima]
            if known and len(known) == len(sets_at):
                mean[OPTIMUM] = float(np.mean(known)) + sh
            index.append((kind, n, ROW_MEAN))
            data.append([mean[c] for c in columns])
            if known:
                hits[OPTIMUM] = f"{len(known)}/{len(sets_at)}"
                index.append((kind, n, ROW_OPT))
                data.append([hits[c] for c in columns])
    table = pd.DataFrame(data, index=pd.MultiIndex.from_tuples(index, names=["kind", "n", "row"]), columns=columns, dtype=object)
    notes = []
    if (vals["method_kind"] == "baseline").any():
        notes.append(f"Baseline methods show {BASELINE_CONVENTIONS[baseline]}.")
    if any(c is not None for c in table[OPTIMUM]) or optima:
        notes.append("= optimum: sets where the method reaches the known optimum (declared by the suite or proven by exact) "
                     "/ sets with a known optimum.")
    notes += _failed_note(runs)
    table.attrs.update(suite=suite, unit=unit, baseline=baseline, layout="methods", notes=notes)
    return table


def is_paper_layout(runs: pd.DataFrame) -> bool:
    """Whether the runs are the paper's experiment: sphere sets and some of the paper's columns."""
    if "suite" in runs.columns and set(runs["suite"].astype(str)) == {"paper-table"}:
        return True
    kinds = set(runs["kind"].astype(str))
    return kinds == {"sphere"} and bool(set(runs["method"].astype(str)) & {m for m, _ in PAPER_COLUMNS})


def table(runs: pd.DataFrame, unit: str = "edges", baseline: str = "suite") -> pd.DataFrame:
    """:func:`paper_table` for the paper's experiment (:func:`is_paper_layout`), else :func:`method_table`."""
    _checked(runs, _RUNS_NEEDED, "runs")
    if is_paper_layout(runs):
        return paper_table(runs, unit, baseline)
    return method_table(runs, unit, baseline)


def title(table: pd.DataFrame) -> str:
    """The one-line title of a table: suite, unit, baseline convention."""
    a = table.attrs
    what = "Chen-Hsieh-Wang table vs ours" if a.get("layout") == "paper" else "mean best per method"
    base = {"best": "best of population", "one": "one draw", "suite": "as each suite method reports"}.get(a.get("baseline"), "?")
    return f"{a.get('suite', '?')}: {what}, in {UNITS.get(a.get('unit'), a.get('unit'))}; baselines: {base}"


def render(table: pd.DataFrame, fmt: str = "markdown") -> str:
    """A table from :func:`paper_table` / :func:`method_table` as text.

    ``"markdown"``: a title line, a blank line, a pipe table, then the notes.
    ``"csv"``: the title and the notes as ``# `` comment lines, then a header
    (index names, then columns) and one line per row (blank cells empty), so
    ``pandas.read_csv(..., comment="#")`` reads it back.
    """
    head = list(table.index.names) + [str(c) for c in table.columns]
    body = [[_fmt(k) for k in (idx if isinstance(idx, tuple) else (idx,))] + [_fmt(v) for v in row]
            for idx, row in zip(table.index, table.itertuples(index=False))]
    notes = list(table.attrs.get("notes", []))
    if fmt == "csv":
        import csv
        import io

        buf = io.StringIO()
        buf.write(f"# {title(table)}\n")
        for note in notes:
            buf.write(f"# {note}\n")
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(head)
        w.writerows(body)
        return buf.getvalue()
    if fmt != "markdown":
        raise InputError(f"unknown table format {fmt!r}; choose from: markdown, csv")
    nidx = len(table.index.names)
    # Blank the repeated leading index cells so each block reads as a group.
    prev: list[str] = []
    shown = []
    for cells in body:
        keys = cells[: nidx - 1]
        shown.append(["" if keys[: i + 1] == prev[: i + 1] else k for i, k in enumerate(keys)] + cells[nidx - 1:])
        prev = keys
    blanks = [[c if c != "" else ("–" if j >= nidx else "") for j, c in enumerate(r)] for r in shown]
    width = [max(len(h), *(len(r[j]) for r in blanks)) if blanks else len(h) for j, h in enumerate(head)]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.rjust(w) if j >= nidx else c.ljust(w) for j, (c, w) in enumerate(zip(cells, width))) + " |"

    rule = "|" + "|".join((":" + "-" * (w + 1) if j < nidx else "-" * (w + 1) + ":") for j, w in enumerate(width)) + "|"
    out = [title(table), "", line(head), rule] + [line(r) for r in blanks]
    if notes:
        out.append("")
        out += notes
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------------------
# re-verification
# ---------------------------------------------------------------------------


def _points_array(v) -> np.ndarray | None:
    if v is None or (not isinstance(v, (list, np.ndarray))) or len(v) == 0:
        return None
    return np.array([np.asarray(p, dtype=np.float64) for p in v], dtype=np.float64)


def _tets_array(v) -> np.ndarray | None:
    if v is None or (not isinstance(v, (list, np.ndarray))) or len(v) == 0:
        return None
    return np.array([np.asarray(t, dtype=np.int64) for t in v], dtype=np.int64)


def _edge_count(tets: np.ndarray) -> int:
    edges = {(int(min(a, b)), int(max(a, b))) for t in tets.tolist() for i, a in enumerate(t) for b in t[i + 1:]}
    return len(edges)


def verify_runs(runs: pd.DataFrame) -> list[str]:
    """Re-check every ok run from the stored data alone; the problems found (empty: all good).

    For each ok row: the stored points are a valid point set of ``n`` points;
    the stored tets pass the exact certificate (:func:`mintet.tetra.verify`);
    ``tetrahedra`` = len(tets); ``best`` = t - n + 3 and equals the internal
    edges counted directly (tet edges minus hull edges); a baseline's ``best``
    is the figure ``best_from`` names and ``baseline_best`` <= ``baseline_one``;
    no result beats a known optimum, and a declared optimum agrees with a
    proven exact one.  Failed rows carry no result and are not checked.
    """
    from mintet.problem import prepare
    from mintet.tetra import verify

    _checked(runs, ("job_id", "instance_id", "n", "status", "best", "tetrahedra", "points", "tets"), "runs")
    problems: list[str] = []
    declared: dict[str, int] = {}
    if "optimum" in runs.columns:
        declared = {str(i): int(o) for i, o in zip(runs["instance_id"], runs["optimum"]) if not pd.isna(o)}
    proven = {str(i): int(b.min()) for i, b in _proven_exact(runs).groupby("instance_id")["best"]} if "method_kind" in runs.columns else {}
    for iid in sorted(set(declared) & set(proven)):
        if declared[iid] != proven[iid]:
            problems.append(f"{iid}: the suite declares optimum {declared[iid]} but exact proved {proven[iid]}")
    optima = {**proven, **declared}
    cache: dict[bytes, object] = {}  # the methods of one set share its points: prepare them once
    for r in _ok(runs).itertuples(index=False):
        d = r._asdict()
        job = str(d["job_id"])
        n = int(d["n"])
        P = _points_array(d["points"])
        if P is None:
            problems.append(f"{job}: no stored points")
            continue
        if P.ndim != 2 or P.shape[1] != 3 or len(P) != n:
            problems.append(f"{job}: stored points have shape {P.shape}, expected ({n}, 3)")
            continue
        key = P.tobytes()
        if key not in cache:
            try:
                cache[key] = prepare(P)
            except InputError as exc:
                cache[key] = exc
        problem = cache[key]
        if isinstance(problem, InputError):
            problems.append(f"{job}: stored points are not a valid point set: {problem}")
            continue
        T = _tets_array(d["tets"])
        if T is None:
            problems.append(f"{job}: no stored tetrahedralization")
            continue
        verdict = verify(problem, T)
        if not verdict:
            problems.append(f"{job}: stored tetrahedralization is invalid: {verdict.reason}")
            continue
        t = len(T)
        e = t - n + 3
        e_direct = _edge_count(T) - problem.hull_edges
        if e_direct != e:  # Euler guarantees equality for a valid one; a mismatch means a bug in verify
            problems.append(f"{job}: {t} tets but {e_direct} internal edges, not t - n + 3 = {e}")
        best, tetra = _num(d["best"]), _num(d["tetrahedra"])
        if tetra != t:
            problems.append(f"{job}: stored tetrahedra = {_fmt(tetra) or 'null'} but the stored tets number {t}")
        if best != e:
            problems.append(f"{job}: stored best = {_fmt(best) or 'null'} internal edges but the stored tets have {e}")
        if str(d.get("method_kind")) == "baseline":
            one, pop = _num(d.get("baseline_one")), _num(d.get("baseline_best"))
            src = d.get("best_from")
            if src in ("baseline_one", "baseline_best") and _num(d.get(src)) != best:
                problems.append(f"{job}: best_from = {src} but {src} = {_fmt(_num(d.get(src))) or 'null'} differs from best = {_fmt(best)}")
            if not (math.isnan(one) or math.isnan(pop)) and pop > one:
                problems.append(f"{job}: baseline_best = {_fmt(pop)} is worse than one draw baseline_one = {_fmt(one)}")
        iid = str(d["instance_id"])
        if iid in optima and e < optima[iid]:
            problems.append(f"{job}: {e} internal edges beats the known optimum {optima[iid]} of {iid}")
    return problems


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------


def _figure(w: float, h: float):
    # A bare Figure with an Agg canvas: no pyplot, no global backend, no display.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path) -> None:
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise InputError(f"cannot write {str(path)!r}: no such folder {str(path.parent)!r}")
    fig.savefig(path, dpi=120)


def _filled(pivot: pd.DataFrame, upto: int) -> pd.DataFrame:
    # A run that reached its target stops early; carrying its last value
    # forward keeps the mean over sets from jumping when the set drops out.
    cols = range(int(pivot.columns.min()), upto + 1)
    return pivot.reindex(columns=cols).ffill(axis=1)


def plot_convergence(generations: pd.DataFrame, runs: pd.DataFrame, path) -> str:
    """Best (solid) and mean (dashed) internal edges per generation, mean over sets.

    One subplot per (kind,) n; one line pair per method, and per island for
    island methods (plus the archipelago's best over its islands); the known
    optimum, when known for every set of a subplot, as a dotted horizontal
    line.  Only ok runs.  Writes a PNG (or any matplotlib format) to ``path``;
    returns a one-line description.  InputError if there is nothing to plot.
    """
    _checked(generations, _GENS_NEEDED, "generations")
    _checked(runs, _RUNS_NEEDED, "runs")
    ok = _ok(runs)
    g = generations[generations["job_id"].isin(set(ok["job_id"]))].copy()
    if not len(g):
        raise InputError("no generation rows of finished runs to plot (baselines have none)")
    kind_of = dict(zip(ok["job_id"], ok["kind"].astype(str)))
    g["kind"] = g["job_id"].map(kind_of)
    g["island"] = g["island"].astype(int)
    g["generation"] = g["generation"].astype(int)
    g["best"] = g["best"].astype(float)
    g["mean"] = g["mean"].astype(float)
    g["init"] = g["init"].astype(object) if "init" in g.columns else None
    multi = g.groupby("method")["island"].nunique()
    methods = list(dict.fromkeys(g["method"]))
    series: list[tuple[str, int | None]] = []
    for m in methods:
        if multi[m] > 1:
            series.append((m, None))  # the archipelago: best over its islands
            series += [(m, i) for i in sorted(g.loc[g["method"] == m, "island"].unique())]
        else:
            series.append((m, 0))
    init_of = {(m, int(i)): v for (m, i), v in g.groupby(["method", "island"])["init"].first().items()}

    def label(m, i):
        if i is None:
            return f"{m} (best island)"
        if multi[m] > 1:
            return f"{m} island {i}" + (f" ({init_of.get((m, i))})" if init_of.get((m, i)) else "")
        return m

    from matplotlib import colormaps
    from matplotlib.ticker import MaxNLocator

    cmap = colormaps["tab20" if len(series) > 10 else "tab10"]
    color = {s: cmap(k % cmap.N) for k, s in enumerate(series)}
    facets = sorted({(str(k), int(n)) for k, n in zip(g["kind"], g["n"])}, key=lambda t: (t[0], t[1]))
    show_kind = len({k for k, _ in facets}) > 1
    ncols = min(4, len(facets))
    nrows = math.ceil(len(facets) / ncols)
    fig = _figure(4.2 * ncols + 2.6, 3.4 * nrows)
    optima = known_optima(runs)
    handles: dict[str, object] = {}
    for k, (kind, n) in enumerate(facets):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        at = g[(g["kind"] == kind) & (g["n"] == n)]
        upto = int(at["generation"].max())
        for m, i in series:
            rows = at[at["method"] == m]
            if i is not None:
                rows = rows[rows["island"] == i]
            if not len(rows):
                continue
            thick = i is None or multi[m] == 1
            for col, style in (("best", "-"), ("mean", "--")):
                if i is None and col == "mean":
                    continue  # the islands' means are drawn per island
                # Per (job, island), carried forward; the archipelago's best is
                # the min over its islands of those (an island that stopped
                # early keeps its last best, it does not drop out of the min).
                piv = _filled(rows.groupby(["job_id", "island", "generation"])[col].min().unstack("generation"), upto)
                per_job = piv.groupby(level="job_id").min() if i is None else piv
                y = per_job.mean(axis=0)
                (h,) = ax.plot(y.index, y.to_numpy(), style, color=color[(m, i)], lw=2.0 if thick and col == "best" else 1.0)
                if col == "best":
                    handles.setdefault(label(m, i), h)
        sets_at = sorted(set(ok.loc[(ok["kind"].astype(str) == kind) & (ok["n"] == n), "instance_id"].astype(str)))
        known = [optima[s] for s in sets_at if s in optima]
        if sets_at and len(known) == len(sets_at):
            h = ax.axhline(float(np.mean(known)), color="black", ls=":", lw=1.2)
            handles.setdefault("optimum", h)
        ax.set_title(f"{kind} n = {n}" if show_kind else f"n = {n}  ({len(sets_at)} sets)")
        ax.set_xlabel("generation")
        ax.set_ylabel("internal edges")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    suite = _suite_name(runs)
    fig.suptitle(f"{suite}: convergence, mean over sets (solid = best, dashed = population mean)")
    fig.legend(list(handles.values()), list(handles), loc="outside right center", fontsize="small")
    _save(fig, path)
    return f"convergence of {len(methods)} method(s) in {len(facets)} panel(s) -> {path}"


def _population(params) -> int | None:
    p = _params(params).get("population")
    return int(p) if isinstance(p, (int, float)) and not isinstance(p, bool) else None


def plot_fig2(runs: pd.DataFrame, path) -> str:
    """The paper's Figure 2: mean internal edges (over sets) against GA population size, one line per n.

    Uses the ok ``ga`` runs and the ``population`` key of their params JSON.
    When several GA variants (init, mutation) are present each gets its own
    line per n.  Returns a one-line description; InputError if no GA run
    states a population.
    """
    _checked(runs, _RUNS_NEEDED + ("params",), "runs")
    ok = _ok(runs)
    ga = ok[ok["method_kind"].astype(str) == "ga"].copy()
    ga["population"] = [_population(p) for p in ga["params"]]
    ga["variant"] = [f"{_params(p).get('init', '?')}/{_params(p).get('mutation', '?')}" for p in ga["params"]]
    ga = ga[ga["population"].notna()]
    if not len(ga):
        raise InputError("no GA runs with a population in their params to plot against population size")
    ga["best"] = ga["best"].astype(float)
    variants = list(dict.fromkeys(ga["variant"]))
    fig = _figure(7.5, 4.8)
    ax = fig.add_subplot(1, 1, 1)
    for (n, variant), grp in ga.groupby(["n", "variant"], sort=True):
        per_set = grp.groupby(["population", "instance_id"])["best"].mean()
        y = per_set.groupby(level="population").mean().sort_index()
        sets = grp["instance_id"].nunique()
        lab = f"n = {n} ({sets} sets)" + (f" {variant}" if len(variants) > 1 else "")
        ax.plot(y.index.astype(int), y.to_numpy(), "o-", label=lab)
    ax.set_xlabel("population size")
    ax.set_ylabel("internal edges (mean over sets)")
    ax.grid(alpha=0.3)
    ax.legend()
    name = "GA_RP, random mutation" if variants == ["rp/random"] else "GA " + ", ".join(variants)
    ax.set_xticks(sorted(int(x) for x in ga["population"].unique()))
    ax.set_title(f"{_suite_name(runs)}: {name} (the paper's Figure 2)")
    _save(fig, path)
    return f"internal edges vs population for n = {', '.join(str(int(n)) for n in sorted(ga['n'].unique()))} -> {path}"


def is_fig2_layout(runs: pd.DataFrame) -> bool:
    """Whether the runs vary the GA population (paper-fig2, or GA-only runs with several populations per n)."""
    if set(runs["suite"].astype(str)) == {"paper-fig2"}:
        return True
    if "params" not in runs.columns or not (runs["method_kind"].astype(str) == "ga").all():
        return False
    pops = pd.Series([_population(p) for p in runs["params"]], index=runs.index)
    return bool(pops.notna().all() and (pops.groupby(runs["n"]).nunique() > 1).any())


def plot(out_dir, path) -> str:
    """The suite's figure: Figure 2 for a population sweep (paper-fig2), convergence otherwise."""
    runs = load_runs(out_dir)
    if is_fig2_layout(runs):
        return plot_fig2(runs, path)
    return plot_convergence(load_generations(out_dir), runs, path)


# ---------------------------------------------------------------------------
# one tetrahedralization: picture and VTU
# ---------------------------------------------------------------------------


def _edges_of(tets: np.ndarray) -> set[tuple[int, int]]:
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
    internal = sorted(_edges_of(T) - hull_edges)
    n, t, e = problem.n, len(T), len(internal)

    fig = _figure(11, 5.4)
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
    _save(fig, path)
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
