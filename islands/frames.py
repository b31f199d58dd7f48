"""A suite run's frames as every report reads them, and the facts the reports share.

:func:`load_runs` / :func:`load_generations` read a folder through
:mod:`mintet.islands.store` and check that the columns a report needs are there
(one-line :class:`~mintet.errors.InputError` otherwise).  The small helpers
below are what the tables (:mod:`mintet.islands.tables`), the re-verification
(:mod:`mintet.islands.verification`) and the figures (:mod:`mintet.islands.plots`) all ask
of a runs frame: which rows are ok, which suite it is, a nullable cell as a
number or as text, and the known optima.

Optimum.  A point set's optimum is known when the suite declares it (the
``optimum`` column: stacked 0, bi-umbrella 1) or an ``exact`` run on it has a
*proven* result: status ``ok`` and nothing in the row saying otherwise (a
``proven`` column that is false, or a ``best_from`` other than
``search``/``optimal``/``proven``, e.g. a time-limited incumbent).
"""

from __future__ import annotations

import json
import math
from typing import Sequence

import numpy as np
import pandas as pd

from mintet.errors import InputError

__all__ = [
    "RUNS_NEEDED",
    "GENERATIONS_NEEDED",
    "load_runs",
    "load_generations",
    "checked",
    "suite_name",
    "params_of",
    "num",
    "ok_runs",
    "cell_text",
    "proven_exact",
    "known_optima",
]

#: The columns without which a runs / generations frame is not a mintet suite run.
RUNS_NEEDED = ("suite", "job_id", "instance_id", "kind", "n", "method", "method_kind", "status", "best")
GENERATIONS_NEEDED = ("job_id", "n", "method", "island", "generation", "best", "mean")
_PROVEN_FROM = (None, "search", "optimal", "proven")


def load_runs(out_dir, points: bool = True) -> pd.DataFrame:
    """The runs of a suite run folder (InputError, one line: no runs, corrupt part, wrong columns).

    ``points`` False leaves out the stored points and tets (all a table needs is the rest).
    """
    from .store import RUNS_SCHEMA, read_runs

    columns = None if points else [c for c in RUNS_SCHEMA.names if c not in ("points", "tets")]
    return checked(read_runs(out_dir, columns), RUNS_NEEDED, f"runs in {str(out_dir)!r}")


def load_generations(out_dir) -> pd.DataFrame:
    """The generation rows of a suite run folder (same errors as :func:`load_runs`)."""
    from .store import read_generations

    return checked(read_generations(out_dir), GENERATIONS_NEEDED, f"generations in {str(out_dir)!r}")


def checked(df: pd.DataFrame, needed: Sequence[str], what: str) -> pd.DataFrame:
    """``df`` itself, or InputError naming the ``needed`` columns it lacks (``what``: whose columns)."""
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise InputError(f"{what} lack the columns {', '.join(missing)}: not a mintet suite run layout")
    return df


def suite_name(runs: pd.DataFrame) -> str:
    """The one suite the runs belong to (InputError for no runs or a mix of suites)."""
    if len(runs) == 0:
        raise InputError("no runs to tabulate")
    names = sorted({str(s) for s in runs["suite"].dropna().unique()})
    if len(names) != 1:
        # Sets and seeds of two suites are not comparable: refuse rather than average them.
        raise InputError(f"the runs mix several suites ({', '.join(names) or 'none'}); tabulate one suite run folder at a time")
    return names[0]


def params_of(row_params) -> dict:
    """A row's ``params`` (JSON text, or already a dict) as a dict; {} when unreadable."""
    if isinstance(row_params, dict):
        return row_params
    try:
        return json.loads(row_params) if isinstance(row_params, str) else {}
    except json.JSONDecodeError:
        return {}


def num(v) -> float:
    """A nullable cell as float (NaN for null)."""
    if v is None or v is pd.NA:
        return math.nan
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def ok_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The rows with status ok (a failed row carries no result)."""
    return runs[runs["status"].astype(str) == "ok"]


def cell_text(v) -> str:
    """A cell for display: up to 2 decimals without trailing zeros; blanks as ''."""
    if v is None or v is pd.NA:
        return ""
    if isinstance(v, (float, np.floating)):
        if math.isnan(v):
            return ""
        s = f"{float(v):.2f}".rstrip("0").rstrip(".")
        return "0" if s == "-0" else s
    return str(v)


def proven_exact(runs: pd.DataFrame) -> pd.DataFrame:
    """The exact rows whose result is a proven optimum (see the module docstring)."""
    ex = ok_runs(runs)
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

    A declared optimum wins over a proven one; :func:`mintet.islands.verification.verify_runs` reports a
    disagreement between the two.
    """
    out: dict[str, int] = {}
    for iid, b in proven_exact(runs).groupby("instance_id")["best"]:
        out[str(iid)] = int(b.min())
    if "optimum" in runs.columns:
        for iid, o in zip(runs["instance_id"], runs["optimum"]):
            if not pd.isna(o):
                out[str(iid)] = int(o)
    return out

