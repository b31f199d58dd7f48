"""The one way mintet starts or joins Ray: :func:`ray_session`.

The suite runner, the archipelagos (``mintet solve --workers``) and the exact
solver's distributed pricing (``mintet exact --workers``) all use it, so a
command starts Ray once, whatever asks for it.  It sits below both the island
model and the exact solver, which is why it is not in ``mintet.islands``.
"""

from __future__ import annotations

import logging
import os
import re
import socket
from contextlib import AbstractContextManager, contextmanager, nullcontext
from typing import Any, Iterator

from mintet.errors import InputError, one_line

__all__ = ["ray_session", "starts_private", "check_workers", "PRIVATE_RAY_CONFIG"]


def _check_reachable(address: str, timeout: float = 5.0) -> None:
    """Fail fast (InputError) if a HOST:PORT or "auto" Ray address has nothing listening.

    ray.init retries an unreachable GCS for minutes, and "auto" happily picks a
    stale address left in Ray's temp folder by a cluster that has since stopped.
    """
    target = address
    if address == "auto":
        try:
            from ray._private.services import canonicalize_bootstrap_address_or_die

            target = canonicalize_bootstrap_address_or_die("auto")
        except ConnectionError as exc:
            raise InputError(f"no running Ray cluster found for --address auto: {one_line(exc)}") from None
        except Exception:
            return  # a private helper that moved: let ray.init decide
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        return  # not HOST:PORT; ray.init will say what is wrong
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as exc:
        found = f" (found {target} for auto)" if address == "auto" else ""
        raise InputError(f"cannot reach the Ray cluster at {target}{found}: {exc.strerror or exc}") from None


#: Ray settings of the private local Ray: what it would spend on metrics and usage reports it does not need.
PRIVATE_RAY_CONFIG = {"enable_metrics_collection": False}


def _init(ray, address: str | None, workers: int | None) -> None:
    quiet = dict(logging_level=logging.WARNING, log_to_driver=False)
    try:
        if address is None:
            # "local": always a fresh instance, even where a `ray start`
            # cluster (or a stale address file of one) is around.
            # A copy: ray.init writes its session's spill folder into the dict it is given, and a
            # second private start in this process would spill into the first one's (and warn).
            ray.init(address="local", num_cpus=workers or os.cpu_count() or 1, include_dashboard=False,
                     _system_config=dict(PRIVATE_RAY_CONFIG), **quiet)
        elif address.startswith("ray://"):
            ray.init(address=address)  # Ray Client forwards unknown kwargs to the server
        else:
            _check_reachable(address)
            ray.init(address=address, **quiet)
        if address is not None:
            check_workers(ray, address)
    except InputError:
        if address is not None and ray.is_initialized():
            ray.shutdown()  # ray_session's own shutdown runs only for a session that started
        raise
    except ray.exceptions.AuthenticationError as exc:
        if address is None:  # e.g. RAY_AUTH_TOKEN_PATH naming a missing file
            raise InputError(f"cannot start a local Ray: {one_line(exc)}") from None
        # Ray's own message is a paragraph; say what to do in one line.
        raise InputError(
            f"the Ray cluster at {address!r} did not accept this client's authentication token (missing or "
            "wrong): put the token that `ray get-auth-token` prints on the head node in ~/.ray/auth_token "
            "here, or in RAY_AUTH_TOKEN (a cluster started with RAY_AUTH_MODE=disabled needs it here too)") from None
    except (ConnectionError, ValueError, RuntimeError) as exc:
        where = f"the Ray cluster at {address!r}" if address else "a local Ray"
        raise InputError(f"cannot start or join {where}: {one_line(exc)}") from None


def _probe(module: str) -> tuple[str, str]:
    """What a worker runs to show it can run mintet: its host name and mintet's version, ``module`` imported."""
    import importlib

    from mintet.results import mintet_version

    importlib.import_module(module)
    return socket.gethostname(), mintet_version()


def _worker_error(exc: BaseException) -> str:
    """The line of a Ray error that says what went wrong on the worker (Ray's own text is a traceback)."""
    lines = [ln.strip() for ln in str(exc).splitlines()]
    found = [ln for ln in lines if re.match(r"^[A-Za-z_.]*(Error|Exception): ", ln)]
    return re.sub(r"\x1b\[[0-9;]*m", "", found[-1] if found else one_line(exc))


def check_workers(ray, address: str, module: str = "mintet._core", timeout: float = 120.0) -> None:
    """InputError (one line) unless a worker on every CPU node of the joined cluster imports ``module``.

    A cluster's nodes have their own Python: a node without mintet (or with
    another version) would fail every task sent to it, each after Ray's
    retries, and say so in a traceback.  Each node with CPUs runs one small
    task first (its worker then serves the run); a node that has not answered
    within ``timeout`` seconds is left to the runner's retries.

    >>> check_workers(ray, "auto")                     # doctest: +SKIP
    """
    remote = ray.remote(num_cpus=0, max_retries=0)(_probe)
    nodes = [] if address.startswith("ray://") else [  # through Ray Client: one task, wherever it runs
        nd for nd in ray.nodes() if nd.get("Alive") and nd.get("Resources", {}).get("CPU", 0) > 0]
    if not nodes:
        refs = {remote.remote(module): "a worker"}
    else:
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        refs = {remote.options(scheduling_strategy=NodeAffinitySchedulingStrategy(nd["NodeID"], soft=False))
                .remote(module): f"node {nd.get('NodeManagerAddress', nd['NodeID'])}" for nd in nodes}
    from mintet.results import mintet_version

    ready, _ = ray.wait(list(refs), num_returns=len(refs), timeout=timeout)
    mine = mintet_version()
    for ref in ready:
        try:
            host, theirs = ray.get(ref)
        except ray.exceptions.RayError as exc:
            raise InputError(f"the workers of the Ray cluster at {address} cannot run mintet ({refs[ref]}: "
                             f"{_worker_error(exc)}): install mintet{'' if mine == 'unknown' else ' ' + mine} "
                             "in the Python its nodes run") from None
        if "unknown" not in (mine, theirs) and theirs != mine:
            raise InputError(f"the Ray cluster at {address} runs mintet {theirs} on {host}, this command "
                             f"{mine}: install the same version on every node")


def _shutdown(ray) -> None:
    """``ray.shutdown()``, the private Ray's autoscaler monitor killed first.

    Ray stops a private Ray's processes one after another, the GCS before the
    monitor; the monitor's SIGTERM handler then blocks on reporting to the
    stopped GCS until Ray kills it, one second later.  Killing it first is
    what Ray ends up doing, a second sooner; where Ray's process table has
    moved, the plain shutdown is left.
    """
    try:
        node = ray._private.worker._global_node
        for info in node.all_processes.get("monitor", ()) if node is not None and node.is_head() else ():
            info.process.kill()
    except Exception:
        pass
    ray.shutdown()


def starts_private(address: str | None = None) -> bool:
    """Whether :func:`ray_session` with this ``address`` would start a private local Ray (no Ray running
    in this process, no address given, none in ``$RAY_ADDRESS``)."""
    import ray

    return not ray.is_initialized() and not (address or os.environ.get("RAY_ADDRESS"))


@contextmanager
def ray_session(address: str | None = None, workers: int | None = None,
                meanwhile: AbstractContextManager | None = None) -> Iterator[Any]:
    """Ray for the duration of a ``with`` block; yields the ``ray`` module.

    Inside an initialised Ray it uses that one and leaves it running (so a
    command starts Ray once, whatever asks for it).  Else with ``address``
    (``"auto"``, ``"HOST:PORT"``, ``"ray://HOST:PORT"``; default
    ``$RAY_ADDRESS``) it joins that cluster, and without one it starts a
    private local Ray of ``workers`` CPUs (default: the machine's) with the
    least Ray allows: no dashboard, no runtime environment, workers' output not
    forwarded, no metrics collection.  Either is left (or shut down) when the
    block ends.  InputError (one line) when Ray cannot be started or joined, or
    the cluster refuses this client's token.

    The private Ray's ports listen on every interface (Ray has no option to bind
    them to loopback), so what guards them is Ray's token authentication, on by
    default from Ray 2.59 (``ray.init`` creates ~/.ray/auth_token if it is
    missing); only an explicit ``RAY_AUTH_MODE=disabled`` turns it off, and
    Ray then warns.

    ``meanwhile``: a context manager entered while a private Ray starts and
    left as soon as it runs or has failed (not used when joining a cluster);
    the suite runner's local lane (ARCHITECTURE.md, "The batch runner on
    Ray") spends those seconds on jobs.

    >>> with ray_session(workers=2) as ray:                      # doctest: +SKIP
    ...     ray.get(ray.remote(lambda: 1).remote())
    1
    """
    import ray

    owned = not ray.is_initialized()
    if owned:
        private = starts_private(address)  # the one rule, which the runner asks too
        address = None if private else address or os.environ.get("RAY_ADDRESS")
        # Only a private start: a cluster is joined in a second, and its driver may sit on a
        # login node that should not compute.
        with meanwhile if meanwhile is not None and private else nullcontext():
            _init(ray, address, workers)
    try:
        yield ray
    finally:
        if owned:
            # On Ctrl-C (or an unexpected error) a failing shutdown must not hide the cause.
            try:
                _shutdown(ray)
            except BaseException:
                pass
