"""``mintet run SUITE``: run a suite's jobs (local Ray, a cluster, or in-process) into Parquet;
``mintet compact DIR``: merge a results folder's small parts."""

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
              help="join a running Ray cluster (auto, HOST:PORT or ray://HOST:PORT) instead of starting one  "
                   "[default: $RAY_ADDRESS if set]")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="jobs at once (Ray)  [default: the machine's or cluster's CPUs]")
@click.option("--resume/--no-resume", default=True, show_default=True,
              help="skip jobs already stored in the folder / start the folder afresh")
@click.option("--retry-failed", is_flag=True,
              help="run again the jobs stored as failed (kept as results otherwise)")
@click.option("--batch-seconds", type=click.FloatRange(min=0), default=2.0, show_default=True,
              help="commit finished jobs at least this often (what a kill may lose besides the jobs in flight)")
@click.option("--ray-after", type=click.FloatRange(min=0), default=6.0, show_default=True,
              help="start a private Ray only once the jobs left look like more than this many seconds of work "
                   "(one core's; they run here until then); 0: at once")
def run(suite: str, out: str | None, executor: str, address: str | None, workers: int | None, resume: bool,
        retry_failed: bool, batch_seconds: float, ray_after: float) -> None:
    """Run SUITE (a built-in name such as paper-table, or a TOML path) and store its results.

    Finished jobs are committed in batches (every 2 s) and the parts merged at
    the end; rerunning the same command resumes an interrupted run.  On Ray a
    job lost with its worker or node is run again (3 runs at most) before it
    counts as failed.  Without --address, $RAY_ADDRESS names the cluster to
    join; without either a private local Ray is started for the command, once
    the work left is worth its start (--ray-after).
    """
    from mintet.islands.runner import RunInterrupted, run_suite
    from mintet.islands.suite import load_suite

    s = load_suite(suite)
    out = out or os.path.join("runs", s.name)
    try:
        summary = run_suite(s, out, executor=executor, address=address, workers=workers, resume=resume,
                            retry_failed=retry_failed, batch_seconds=batch_seconds, ray_after=ray_after)
    except RunInterrupted as exc:
        click.echo(exc.summary.text(), err=True)
        sys.exit(130)
    click.echo(summary.text())


@click.command()
@click.argument("folder", metavar="DIR", type=click.Path(file_okay=False))
def compact(folder: str) -> None:
    """Merge the small parts of the results folder DIR into one (atomic; `mintet run` does it on finishing)."""
    from mintet.islands.store import compact_folder

    click.echo(compact_folder(folder))
