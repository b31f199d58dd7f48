"""The result tables of a suite run: the paper's table beside ours, or one column per method.

Functions over the runs DataFrame of :mod:`mintet.islands.store` (read with
:func:`mintet.islands.frames.load_runs`); :func:`render` turns a table into markdown
or CSV.  No click: ``cli/analysis.py`` parses, calls one function, prints.

Units.  The stored ``best`` is always internal edges e.  A table can be shown
in edges or in tetrahedra, t = e + n - 3 (Euler; README "What it does"), and its title
says which.  The paper's published table is internal edges (its caption says
tetrahedra; its n = 10 values are below the minimum n - 3 = 7 tetrahedra), so
its values are converted like ours.

Baselines.  A baseline run stores both figures: ``baseline_one`` (one draw:
one random peeling, the x-ordered peeling, the max-degree pulling) and
``baseline_best`` (the best chromosome of a GA-sized initial population).
``baseline="suite"`` (the default) shows whatever each method's ``report``
setting put in ``best`` -- in paper-table our reading of the paper: RP the best
of the population, OP and pulling one draw; ``"best"`` the best of the
population everywhere, ``"one"`` one draw everywhere.
The other figure is always shown on its own row, and the title names the
convention.

Optima are those of :func:`mintet.islands.frames.known_optima` (declared by the suite
or proven by an exact run).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pandas as pd

from mintet.errors import InputError

from .frames import RUNS_NEEDED, cell_text, checked, known_optima, num, ok_runs, suite_name

__all__ = [
    "PAPER_TABLE",
    "PAPER_COLUMNS",
    "OUR_COLUMNS",
    "UNITS",
    "BASELINE_CONVENTIONS",
    "paper_table",
    "method_table",
    "table",
    "is_paper_layout",
    "title",
    "render",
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
FILE_KIND = "file"  # the kind of a suite's file instances (mintet.islands.suite.FILE_KIND)

#: Chen, Hsieh and Wang's published table, mean over 10 sphere sets per n.
#: The values are INTERNAL EDGES although the caption says tetrahedra
#: (README "What it does").  Order as PAPER_COLUMNS.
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
ROW_GAP = "exact gap"


def _gap_text(runs: pd.DataFrame, sets: list[str], optima: dict[str, int], method: str | None = None) -> str | None:
    """Mean gap (best minus proven lower bound, in edges = in tets) of exact runs on the sets without a known optimum.

    ``"g (k sets)"``; None when every set's optimum is known or no exact run
    stored a lower bound.  ``method``: only that exact method's runs.
    """
    if "lower_bound" not in runs.columns:
        return None
    ex = ok_runs(runs)
    ex = ex[(ex["method_kind"].astype(str) == "exact") & ex["instance_id"].astype(str).isin(sets)]
    if method is not None:
        ex = ex[ex["method"].astype(str) == method]
    ex = ex[~ex["instance_id"].astype(str).isin(optima) & ex["lower_bound"].notna() & ex["best"].notna()]
    if not len(ex):
        return None
    per_set = ex.groupby(ex["instance_id"].astype(str)).agg(best=("best", "min"), bound=("lower_bound", "max"))
    gaps = (per_set["best"] - per_set["bound"]).astype(float)
    return f"{cell_text(float(gaps.mean()))} ({len(gaps)} set{'s' if len(gaps) != 1 else ''})"


_GAP_NOTE = ("exact gap: where no optimum is known, the mean over those sets of the exact run's best minus its proven "
             "lower bound (internal edges, = tetrahedra), and how many sets.")


def _values(runs: pd.DataFrame, baseline: str) -> pd.DataFrame:
    """One row per ok run: instance, method, ``value`` (edges, per the convention) and ``other``.

    ``other`` is the baseline figure the convention does not show (NaN for
    non-baseline methods).
    """
    if baseline not in BASELINE_CONVENTIONS:
        raise InputError(f"unknown baseline convention {baseline!r}; choose from: {', '.join(BASELINE_CONVENTIONS)}")
    ok = ok_runs(runs)
    rows = []
    for r in ok.itertuples(index=False):
        d = r._asdict()
        best = num(d.get("best"))
        one, pop = num(d.get("baseline_one")), num(d.get("baseline_best"))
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
    checked(runs, RUNS_NEEDED, "runs")
    suite = suite_name(runs)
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
    gaps_shown = False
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
        gap = _gap_text(runs, sets_at, optima)
        if gap is not None:
            gaps_shown = True
            index.append((n, ROW_GAP))
            data.append([gap if c == OPTIMUM else None for c in columns])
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
    if gaps_shown:
        notes.append(_GAP_NOTE)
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
    checked(runs, RUNS_NEEDED, "runs")
    suite = suite_name(runs)
    vals = _values(runs, baseline)
    optima = known_optima(runs)
    order = runs.sort_values("job_index") if "job_index" in runs.columns else runs
    methods = list(dict.fromkeys(str(m) for m in order["method"]))
    columns = ["sets"] + methods + [OPTIMUM]
    kinds = list(dict.fromkeys(str(k) for k in order["kind"]))
    gaps_shown = totals_shown = False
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
            gap = {m: _gap_text(runs, sets_at, optima, m) for m in methods}
            if any(v is not None for v in gap.values()):
                gaps_shown = True
                index.append((kind, n, ROW_GAP))
                data.append([gap.get(c) for c in columns])
        if kind == FILE_KIND and len({int(n) for n in runs.loc[runs["kind"].astype(str) == kind, "n"].dropna()}) > 1:
            # Pieces of a folder come in all sizes: their total is the row a user reads first.
            totals_shown = True
            index.append((kind, "all", ROW_MEAN))
            data.append(_file_totals(runs, vals, kind, columns, optima, unit))
    table = pd.DataFrame(data, index=pd.MultiIndex.from_tuples(index, names=["kind", "n", "row"]), columns=columns, dtype=object)
    notes = []
    if (vals["method_kind"] == "baseline").any():
        notes.append(f"Baseline methods show {BASELINE_CONVENTIONS[baseline]}.")
    if any(c is not None for c in table[OPTIMUM]) or optima:
        notes.append("= optimum: sets where the method reaches the known optimum (declared by the suite or proven by exact) "
                     "/ sets with a known optimum.")
    if gaps_shown:
        notes.append(_GAP_NOTE)
    if totals_shown:
        notes.append("Row 'file all': the mean over every file of the suite (whatever its n), "
                     "and in column sets the number of files.")
    notes += _failed_note(runs)
    table.attrs.update(suite=suite, unit=unit, baseline=baseline, layout="methods", notes=notes)
    return table


def _file_totals(runs: pd.DataFrame, vals: pd.DataFrame, kind: str, columns: list[str], optima: dict[str, int],
                 unit: str) -> list:
    """The (file, all) row: each method's mean over all files (in ``unit``), the files, the mean optimum if known for all."""
    row = dict.fromkeys(columns)
    sets = runs.loc[runs["kind"].astype(str) == kind, ["instance_id", "n"]].drop_duplicates("instance_id")
    row["sets"] = len(sets)
    shift = {str(i): _shift(unit, int(n)) for i, n in zip(sets["instance_id"], sets["n"]) if not pd.isna(n)}
    at = vals[vals["kind"] == kind]
    for m, g in at.groupby("method"):
        row[m] = float(np.mean([v + shift[i] for v, i in zip(g["value"], g["instance_id"])]))
    known = [optima[i] + shift[i] for i in shift if i in optima]
    if known and len(known) == len(shift):
        row[OPTIMUM] = float(np.mean(known))
    return [row[c] for c in columns]


def is_paper_layout(runs: pd.DataFrame) -> bool:
    """Whether the runs are the paper's experiment: sphere sets and every one of the paper's seven columns.

    A suite that merely names a method ``pulling`` (or has a few of the paper's
    methods) gets the table of its own methods (:func:`method_table`).
    """
    kinds = set(runs["kind"].astype(str))
    methods = set(runs["method"].astype(str))
    return kinds == {"sphere"} and {m for m, _ in PAPER_COLUMNS} <= methods


def table(runs: pd.DataFrame, unit: str = "edges", baseline: str = "suite") -> pd.DataFrame:
    """:func:`paper_table` for the paper's experiment (:func:`is_paper_layout`), else :func:`method_table`."""
    checked(runs, RUNS_NEEDED, "runs")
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
    body = [[cell_text(k) for k in (idx if isinstance(idx, tuple) else (idx,))] + [cell_text(v) for v in row]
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

