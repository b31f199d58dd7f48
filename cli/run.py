"""``mintet run SUITE``: run a suite's jobs (local Ray, a cluster, or in-process) into Parquet."""

from __future__ import annotations

import os
import sys

import click


@click.command()
@click.argument("suite")
@click.option("--out", "out", type=click.Path(file_okay=False), default=None,
              help="results folder  [default: runs/<suite name>]")
@click.option("--executor", type=click.Choice(["ray", "local"]), default="ray", show_default=True,
              help="ray: Ray tasks; local: one job after another in this process")
@click.option("--address", default=None,
              help="join a running Ray cluster (auto, HOST:PORT or ray://HOST:PORT) instead of starting one")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="jobs at once (Ray)  [default: the machine's or cluster's CPUs]")
@click.option("--resume/--no-resume", default=True, show_default=True,
              help="skip jobs already stored in the folder / start the folder afresh")
@click.option("--retry-failed", is_flag=True,
              help="run again the jobs stored as failed (kept as results otherwise)")
def run(suite: str, out: str | None, executor: str, address: str | None, workers: int | None, resume: bool,
        retry_failed: bool) -> None:
    """Run SUITE (a built-in name such as paper-table, or a TOML path) and store its results.

    Each job's runs and generations parts are written as it finishes; rerunning
    the same command resumes an interrupted run.  On Ray a job lost with its
    worker or node is run again (3 runs at most) before it counts as failed.
    """
    from mintet.islands.runner import RunInterrupted, run_suite
    from mintet.islands.suite import load_suite

    s = load_suite(suite)
    out = out or os.path.join("runs", s.name)
    try:
        summary = run_suite(s, out, executor=executor, address=address, workers=workers, resume=resume,
                            retry_failed=retry_failed)
    except RunInterrupted as exc:
        click.echo(exc.summary.text(), err=True)
        sys.exit(130)
    click.echo(summary.text())
