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


def _best_so_far(rows: pd.DataFrame, upto: int) -> pd.Series:
    """Mean over the jobs of each job's best so far, per generation 0..upto.

    A job's best is the min over its islands (one island for a GA or local
    search), carried forward past the generation where the job stopped.
    """
    piv = _filled(rows.groupby(["job_id", "island", "generation"])["best"].min().unstack("generation"), upto)
    return piv.groupby(level="job_id").min().cummin(axis=1).mean(axis=0)


def plot_convergence(generations: pd.DataFrame, runs: pd.DataFrame, path) -> str:
    """Best internal edges so far against the generation, mean over the point sets.

    One panel per (kind,) n and one line per method: the best so far of a GA
    or a local search, and of an island method its best over all islands
    (the archipelago's best); each the mean over the panel's sets, a run that
    stopped early (target reached) carried forward.  The known optimum, when
    known for every set of a panel, is a dotted black line and the pulling
    baseline (mean over the sets), when the suite has it, a dashed grey one:
    the figure to beat; both under the method lines.  The generation axis is linear up to 1 and logarithmic
    beyond (symlog), so the early descent, where most edges go, is not
    squeezed against the axis.  Only ok runs.  Writes a PNG (or any
    matplotlib format) to ``path``; returns a one-line description.
    InputError if there is nothing to plot.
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
    methods = list(dict.fromkeys(g["method"]))
    islands = g.groupby("method")["island"].nunique()

    def label(m: str) -> str:
        return f"{m} (best of {islands[m]} islands)" if islands[m] > 1 else m

    from matplotlib import colormaps
    from matplotlib.lines import Line2D
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    cmap = colormaps["tab10"]
    color = {m: cmap(k % cmap.N) for k, m in enumerate(methods)}
    pulling = ok[(ok["method_kind"].astype(str) == "baseline") & (ok["method"].astype(str) == "pulling")]
    facets = sorted({(str(k), int(n)) for k, n in zip(g["kind"], g["n"])}, key=lambda t: (t[0], t[1]))
    show_kind = len({k for k, _ in facets}) > 1
    ncols = min(4, len(facets))
    nrows = math.ceil(len(facets) / ncols)
    fig = figure(4.2 * ncols + 2.8, 3.9 * nrows + 0.4)
    optima = known_optima(runs)
    handles: dict[str, object] = {}
    for k, (kind, n) in enumerate(facets):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        at = g[(g["kind"] == kind) & (g["n"] == n)]
        upto = int(at["generation"].max())
        for m in methods:
            rows = at[at["method"] == m]
            if not len(rows):
                continue
            y = _best_so_far(rows, upto)
            # Steps: a best changes between generations, it is not interpolated.
            ax.plot(y.index, y.to_numpy(), drawstyle="steps-post", color=color[m], lw=1.8,
                    marker="o" if len(y) == 1 else None)  # a dot: every run ended at generation 0
            handles.setdefault(label(m), Line2D([], [], color=color[m], lw=1.8))
        in_panel = (ok["kind"].astype(str) == kind) & (ok["n"] == n)
        sets_at = sorted(set(ok.loc[in_panel, "instance_id"].astype(str)))
        base = pulling[(pulling["kind"].astype(str) == kind) & (pulling["n"] == n)]["best"].astype(float)
        if len(base):
            h = ax.axhline(float(base.mean()), color="0.45", ls="--", lw=1.1, zorder=1)
            handles.setdefault("pulling (baseline)", h)
        known = [optima[s] for s in sets_at if s in optima]
        if sets_at and len(known) == len(sets_at):
            h = ax.axhline(float(np.mean(known)), color="black", ls=":", lw=1.3, zorder=1)
            handles.setdefault("optimum", h)
        ax.set_title(f"{kind} n = {n}" if show_kind else f"n = {n}  ({len(sets_at)} sets)")
        ax.set_xscale("symlog", linthresh=1, linscale=0.5)
        ax.set_xlim(0, max(upto, 1) * 1.05)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        ax.set_xlabel("generation")
        ax.set_ylabel("internal edges")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
        # Room above and below, so a line at the optimum or the start is not lost in the frame.
        ys = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.lines])
        lo, hi = float(np.nanmin(ys)), float(np.nanmax(ys))
        pad = max(0.5, 0.04 * (hi - lo))
        ax.set_ylim(lo - pad, hi + pad)
        ax.grid(alpha=0.3, which="major")
    suite = suite_name(runs)
    fig.suptitle(f"{suite}: best internal edges so far, mean over the sets of each panel")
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

