"""The figures of a suite run: convergence per generation, or the paper's Figure 2.

:func:`plot` picks the figure a folder calls for: Figure 2 (internal edges
against GA population size) for a population sweep such as paper-fig2, the
convergence figure otherwise.  Figures are drawn on a bare Agg canvas
(:func:`mintet.render.figure`): no pyplot, no display needed.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from mintet.errors import InputError
from mintet.render import figure, save_figure

from .frames import (GENERATIONS_NEEDED, RUNS_NEEDED, checked, known_optima, load_generations, load_runs,
                     ok_runs, params_of, suite_name)

__all__ = ["plot_convergence", "plot_fig2", "is_fig2_layout", "plot"]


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
    checked(generations, GENERATIONS_NEEDED, "generations")
    checked(runs, RUNS_NEEDED, "runs")
    ok = ok_runs(runs)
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
    fig = figure(4.2 * ncols + 2.6, 3.4 * nrows)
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
    suite = suite_name(runs)
    fig.suptitle(f"{suite}: convergence, mean over sets (solid = best, dashed = population mean)")
    fig.legend(list(handles.values()), list(handles), loc="outside right center", fontsize="small")
    save_figure(fig, path)
    return f"convergence of {len(methods)} method(s) in {len(facets)} panel(s) -> {path}"


def _population(params) -> int | None:
    p = params_of(params).get("population")
    return int(p) if isinstance(p, (int, float)) and not isinstance(p, bool) else None


def plot_fig2(runs: pd.DataFrame, path) -> str:
    """The paper's Figure 2: mean internal edges (over sets) against GA population size, one line per n.

    Uses the ok ``ga`` runs and the ``population`` key of their params JSON.
    When several GA variants (init, mutation) are present each gets its own
    line per n.  Returns a one-line description; InputError if no GA run
    states a population.
    """
    checked(runs, RUNS_NEEDED + ("params",), "runs")
    ok = ok_runs(runs)
    ga = ok[ok["method_kind"].astype(str) == "ga"].copy()
    ga["population"] = [_population(p) for p in ga["params"]]
    ga["variant"] = [f"{params_of(p).get('init', '?')}/{params_of(p).get('mutation', '?')}" for p in ga["params"]]
    ga = ga[ga["population"].notna()]
    if not len(ga):
        raise InputError("no GA runs with a population in their params to plot against population size")
    ga["best"] = ga["best"].astype(float)
    variants = list(dict.fromkeys(ga["variant"]))
    fig = figure(7.5, 4.8)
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
    ax.set_title(f"{suite_name(runs)}: {name} (the paper's Figure 2)")
    save_figure(fig, path)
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

