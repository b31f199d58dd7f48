"""One job, executed: a suite's (instance, method) pair -> its runs row and generation rows.

:func:`execute_job` runs anywhere (the driver or a Ray worker): it builds the
instance's points from the job's seed, runs the job's method kind
(:mod:`mintet.islands.methods`), makes sure the result is verified -- once: by
the search itself (a kind marked ``verified``) or here -- and returns the rows
in the store's layout (:mod:`mintet.islands.parts`).  A job's own failure --
bad input, a bad parameter, an invalid result -- is a ``failed`` row, never an
exception; an interrupt (KeyboardInterrupt) is not a failure and propagates.
:func:`execute_batch` runs several jobs and returns their rows as the two
tables (what a Ray task sends back).

The jobs of one point set follow each other in a suite's order, so the last
few prepared point sets (hull, sign cache, compiled twin) are kept per
process and shared by their jobs: a prepared set is a pure function of the
job's instance keys (a file's: its digest), so sharing it changes nothing but
the time.
"""

from __future__ import annotations

import json
import time
from collections import OrderedDict

import pyarrow as pa

from mintet.errors import InputError
from mintet.points import generate
from mintet.problem import Problem, prepare
from mintet.reference.verify import verify

from .executors import one_line
from .methods import KINDS
from .parts import generations_table, runs_table
from .suite import Job

__all__ = ["execute_job", "execute_batch", "failed_row", "failed_batch", "instance"]

_CACHE: OrderedDict = OrderedDict()
_CACHE_SIZE = 4


def instance(job: Job) -> Problem:
    """The job's prepared point set (InputError if its points are no polyhedron), cached per process."""
    key = (job.instance_id, job.digest) if job.points is not None else (job.kind, job.n, tuple(job.points_entropy))
    hit = _CACHE.get(key)
    if hit is None:
        try:
            hit = prepare(job.points if job.points is not None else generate(job.kind, job.n, job.points_seed()))
        except InputError as exc:
            hit = exc
        _CACHE[key] = hit
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    if isinstance(hit, InputError):
        raise InputError(str(hit))
    return hit


def _base_row(job: Job) -> dict:
    return {
        "suite": job.suite,
        "job_index": job.index,
        "job_id": job.job_id,
        "instance_id": job.instance_id,
        "kind": job.kind,
        "n": job.n,
        "set": job.set,
        "optimum": job.optimum,
        "method": job.method,
        "method_kind": job.method_kind,
        "params": json.dumps(job.params, sort_keys=True),
        "seed": job.seed,
        "method_seed": job.method_seed,
        "status": "failed",
        "error": None,
        "points": [],
        "tets": [],
    }


def failed_row(job: Job, error: str, points=None, seconds: float | None = None) -> dict:
    """The runs row of a job that did not produce a result (``points``: the instance's, if it was built)."""
    row = _base_row(job)
    row.update(error=error, points=[] if points is None else points, seconds=seconds)
    return row


def _gen_row(job: Job, r: dict) -> dict:
    """A generations row of ``job`` from one history row of its method (see methods.Outcome).

    Keys the schema lacks are left in (the table ignores them), missing ones
    become nulls in the table: a row per generation is made here, so nothing
    else is done per row.
    """
    return {"migrants_in": 0, **r, "suite": job.suite, "job_id": job.job_id, "instance_id": job.instance_id,
            "n": job.n, "method": job.method}


def execute_job(job: Job) -> tuple[dict, list[dict]]:
    """Run one job: (its runs row, its generations rows).  Never raises for a job's own failure.

    The result is a pure function of ``job`` apart from the ``seconds`` fields.
    KeyboardInterrupt (and other BaseExceptions) propagate: an interrupted job
    is not a failed one.
    """
    t0 = time.perf_counter()
    points = None
    try:
        if job.error is not None:
            raise InputError(job.error)
        problem = instance(job)
        points = problem.points
        kind = KINDS.get(job.method_kind)
        if kind is None:
            raise InputError(f"unknown method kind {job.method_kind!r}")
        out = kind.run(job, problem)
        T = out.best
        tets = T.tet_array()
        # Nothing is stored that the certificate does not accept: the searches check
        # their best themselves, the rest is checked here.
        if not kind.verified:
            verdict = verify(problem, tets)
            if not verdict:
                raise AssertionError(f"invalid tetrahedralization: {verdict.reason}")
        row = _base_row(job)
        row.update(out.fields)
        row.update(
            status="ok",
            best=int(T.internal_edges),
            tetrahedra=int(T.tetrahedra),
            seconds=time.perf_counter() - t0,
            points=points,
            tets=tets,
        )
        return row, [_gen_row(job, r) for r in out.history]
    except Exception as exc:  # a job's failure is data, not the suite's end
        return failed_row(job, one_line(exc), points, time.perf_counter() - t0), []


def execute_batch(jobs: list[Job]) -> tuple[pa.Table, pa.Table]:
    """Run the jobs in order: (their runs rows, their generation rows) as tables of the two schemas."""
    rows, gens = [], []
    for job in jobs:
        row, g = execute_job(job)
        rows.append(row)
        gens.extend(g)
    return runs_table(rows), generations_table(gens)


def failed_batch(job: Job, error: str) -> tuple[pa.Table, pa.Table]:
    """The tables of one job that did not produce a result (e.g. lost to the cluster ``ATTEMPTS`` times)."""
    return runs_table([failed_row(job, error)]), generations_table([])
