"""Running cells: one cell's numbers (``compute_cell``), and the executors that run many.

A task is a whole cell (``pwdsim train`` of one profile at one level, all its replicas, in
one process), so that a task takes from a fraction of a second to minutes and the cost of
sending it is negligible. A cell's numbers are ``pwdsim.sim.compare.summarise`` of that
training run, the numbers ``pwdsim compare`` prints; they depend only on the cell (its
replicas are seeded from its root seed), never on where or in what order it runs.

Executors:

- ``local``: ``pwdsim.sim.engine.pool.Pool``, spawned processes on this machine (SIGINT ignored in
  them; the command answers Ctrl-C). A worker that dies (killed, out of memory) breaks
  Python's pool: every cell then in flight is sent again to a new pool, up to
  ``MAX_ATTEMPTS`` times each; a cell in flight at that many deaths is recorded as failed.
- ``dask``: Dask distributed (the ``dask`` extra): a ``LocalCluster`` of ``workers``
  processes of one thread each, or the scheduler at ``scheduler``. Dask itself reruns the
  task of a worker that dies (its ``allowed-failures``, 3 by default); a task that exhausts
  them (``KilledWorker``) is recorded as failed. A result lost on its way here (a worker
  killed just as it finished) is submitted again, up to ``MAX_ATTEMPTS`` times.

Each worker process loads numba's compiled kernel once, from the on-disk cache
(``pwdsim.sim.jit``), and keeps it for every task it runs.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import threading
import uuid
from collections.abc import Callable, Iterable
from typing import Any

from pwdsim.errors import DependencyError, PwdsimError, SettingsError, install_command

#: How often a cell is sent again after the worker running it died, before it is failed.
MAX_ATTEMPTS = 3

#: Cells in flight per local worker: enough to keep each busy, few enough that a dead worker
#: costs little to redo.
IN_FLIGHT_PER_WORKER = 2

#: The metric columns of ``cells.csv``, as ``pwdsim compare`` names them (its regret interval
#: in two columns), and what the exact optimum and the learned policy are.
METRIC_COLUMNS = ("correct_rate", "regret_mean", "regret_low", "regret_high", "last_return",
                  "median_epoch_optimal", "optimal", "base_optimal", "learned", "learned_share")

OnResult = Callable[[int, dict[str, Any]], None]

#: What a sweep whose workers die as they start is told: the usual cause is a script that
#: runs a sweep without ``if __name__ == "__main__":``, which each spawned worker re-runs.
NO_MAIN_GUARD = ("the worker processes died as they started, twice; if a Python script runs "
                 "this sweep, put the call under if __name__ == \"__main__\": (each worker "
                 "imports the script again; docs/sweeps.md)")


def compute_cell(cell) -> dict[str, Any]:
    """The numbers of one cell: ``{"status": "ok", metric: value}`` or ``{"status":
    "failed", "error": message}`` for a cell that cannot run (a learner refusing a model).
    Runs in a worker; the numbers equal ``pwdsim train`` (and ``pwdsim compare``) of it."""
    from pwdsim.report.notation import label
    from pwdsim.sim.compare import summarise
    from pwdsim.sim.experiment import train

    try:
        result = train(cell.profile, cell.settings, cell.engagement, workers=1)
        level = result.levels[0]
        s = summarise(cell.settings.agent, level)
        solution = level.solution
        action, share = level.policy_shares()[0]
        base = ""
        if cell.base_profile is not None:
            base = _optimal_text(_solution(cell.base_profile, cell.settings, cell.engagement))
        return {
            "status": "ok",
            "correct_rate": s.correct_rate,
            "regret_mean": s.regret_mean,
            "regret_low": s.regret_ci[0] if s.regret_ci is not None else math.nan,
            "regret_high": s.regret_ci[1] if s.regret_ci is not None else math.nan,
            "last_return": s.last_return,
            "median_epoch_optimal": s.median_epoch_optimal,
            "optimal": _optimal_text(solution),
            "base_optimal": base,
            "learned": label(solution.actions[action]),
            "learned_share": share,
            "error": "",
        }
    except PwdsimError as exc:
        return {"status": "failed", "error": " ".join(exc.lines())}
    except MemoryError:
        return {"status": "failed", "error": "not enough memory for this cell; lower its seeds "
                "or epochs"}


def _optimal_text(solution) -> str:
    from pwdsim.report.notation import label

    return " or ".join(label(solution.actions[a]) for a in solution.optimal)


def _solution(profile, settings, engagement: str):
    """The exact solution a learner is measured against at ``engagement``, as ``train`` has it."""
    from pwdsim.sim.experiment import session_model
    from pwdsim.sim.model.mdp import compile_model
    from pwdsim.sim.model.session import SESSION_LEVEL
    from pwdsim.sim.exact.solve import solution_of

    if engagement == SESSION_LEVEL:
        return session_model(profile, settings)[1]
    return solution_of(compile_model(profile, engagement, settings), float(settings.gamma))


def failed(message: str) -> dict[str, Any]:
    return {"status": "failed", "error": message}


def run_local(cells: Iterable, on_result: OnResult, *, workers: int | None = None) -> None:
    """Run ``cells`` in a local pool of ``workers`` processes (default: the machine's cores),
    calling ``on_result(index, row)`` in this process as each finishes, in any order."""
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    from pwdsim.sim.engine.pool import Pool

    todo = list(cells)
    n = _workers(workers, len(todo))
    attempts = {c.index: 0 for c in todo}
    queue = list(reversed(todo))  # popped from the end: in cell order
    dead_pools = 0  # pools in a row that broke before finishing any cell
    while queue:
        pool = Pool(n)
        pending: dict = {}
        broken = False
        finished = 0
        try:
            while queue or pending:
                while queue and len(pending) < IN_FLIGHT_PER_WORKER * n and not broken:
                    cell = queue.pop()
                    attempts[cell.index] += 1
                    pending[pool.submit_call(compute_cell, cell)] = cell
                if not pending:
                    break
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                # in cell order when several finished at once (a set has no order of its own):
                # a sweep stopped there then keeps a prefix of the cells one worker ran
                for future in sorted(done, key=lambda f: pending[f].index):
                    cell = pending.pop(future)
                    try:
                        row = future.result()
                    except BrokenProcessPool:
                        broken = True
                        if attempts[cell.index] >= MAX_ATTEMPTS:
                            on_result(cell.index, failed(
                                f"the worker running this cell died {MAX_ATTEMPTS} times "
                                "(out of memory, or killed)"))
                        else:
                            queue.append(cell)
                        continue
                    finished += 1
                    on_result(cell.index, row)
                if broken and not pending:
                    break
        finally:
            pool.close()
        dead_pools = dead_pools + 1 if broken and not finished else 0
        if dead_pools >= 2:
            raise SettingsError(NO_MAIN_GUARD)


def _workers(workers: int | None, n_cells: int) -> int:
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise SettingsError(f"--workers must be a whole number of at least 1, not {workers!r}")
    return max(1, min(workers, n_cells))


def require_dask() -> None:
    """``DependencyError`` naming the extra when Dask distributed is not installed."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise DependencyError(f"--executor dask needs Dask distributed; install it with: "
                              f"{install_command('dask')}") from None


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored while a LocalCluster starts its worker processes, which inherit that
    (an ignored signal stays ignored across exec, and Python then installs no handler of its
    own): a Ctrl-C, which a terminal sends to every process of the command, then reaches this
    process alone, which stops the sweep and the cluster; without it each worker prints its
    own KeyboardInterrupt traceback and the cluster cannot be closed. A Ctrl-C in the few
    seconds the cluster takes to start is lost (press it again)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_dask(cells: Iterable, on_result: OnResult, *, workers: int | None = None,
             scheduler: str | None = None) -> None:
    """Run ``cells`` on Dask: a ``LocalCluster`` of ``workers`` processes (default: the
    machine's cores) started here and stopped at the end, or the cluster whose scheduler is
    at ``scheduler`` (``tcp://host:8786``). ``on_result(index, row)`` as each finishes."""
    require_dask()
    import logging

    from distributed import Client, LocalCluster

    todo = list(cells)
    for name in ("distributed", "distributed.nanny", "distributed.worker", "distributed.scheduler"):
        logging.getLogger(name).setLevel(logging.ERROR)  # a worker's death is ours to report
    cluster = None
    try:
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise SettingsError(f"--scheduler {scheduler}: cannot reach a Dask scheduler "
                                    f"there ({exc}); start one (dask scheduler), or leave "
                                    "--scheduler out to start a cluster here") from None
        else:
            n = _workers(workers, len(todo))
            with _sigint_ignored():
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", silence_logs=logging.ERROR)
                client = Client(cluster)
        try:
            _gather_dask(client, todo, on_result)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


def _gather_dask(client, todo: list, on_result: OnResult) -> None:
    """Submit every cell of ``todo`` to ``client`` and hand each row to ``on_result`` as it
    finishes. A task whose worker died too often (Dask's ``KilledWorker``) is
    recorded as failed. A task lost between the cluster and here (cancelled, or a
    connection closed while its result was fetched: a worker that died just as it finished
    can leave its result unreachable) is submitted again under a new key, up to
    ``MAX_ATTEMPTS`` times, since the cell's numbers do not depend on where it runs. Any
    other exception is the cell's own (``compute_cell`` turns pwdsim's errors into rows), so
    it is recorded with its type and message rather than blamed on the worker."""
    from distributed import KilledWorker, as_completed
    from distributed.client import FutureCancelledError

    run = uuid.uuid4().hex[:12]  # a cluster that outlives this sweep never hands back
    attempts = dict.fromkeys(range(len(todo)), 0)  # another run's result (another pwdsim's)

    def submit(i: int):
        attempts[i] += 1
        cell = todo[i]
        return client.submit(compute_cell, cell, pure=False,
                             key=f"pwdsim-cell-{cell.key}-{run}-{attempts[i]}")

    futures = {submit(i): i for i in range(len(todo))}
    pending = as_completed(list(futures))
    for future in pending:
        i = futures.pop(future)
        try:
            row = future.result()
        except KilledWorker:
            row = failed("the Dask worker running this cell died too often (KilledWorker); "
                         "is it out of memory?")
        except (FutureCancelledError, OSError) as exc:
            if attempts[i] < MAX_ATTEMPTS:
                again = submit(i)
                futures[again] = i
                pending.add(again)
                continue
            row = failed(f"the Dask cluster lost this cell's result {MAX_ATTEMPTS} times "
                         f"({type(exc).__name__}: {exc}); is the cluster stable?")
        except Exception as exc:
            row = failed(f"the cell raised {type(exc).__name__}: {exc} (a fault in pwdsim: "
                         "please report it with the sweep file)")
        on_result(todo[i].index, row)

