"""Sweeps: the same numbers on any executor, resumed or not, with workers killed; a cell is
``pwdsim compare`` of it; bad sweep files get line-numbered errors (docs/sweeps.md)."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from pwdsim.errors import SettingsError
from pwdsim.sweep.cells import load_sweep
from pwdsim.sweep.runner import run_sweep

#: Small but not instant: a cell takes tens of milliseconds, so that a worker killed after
#: the first cell has others in flight.
SMALL = """\
description: a small sweep for the tests
settings: {seeds: 12, epochs: 20}
cells:
  - {profile: mci, engagement: low}
  - {profile: moderate, engagement: high}
axes:
  learners: [q-learning, epsilon-decay]
  alpha: [0.03, 0.1]
"""


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> tuple[Path, str]:
    """The small sweep, run once uninterrupted in this process's local pool of 2."""
    folder = tmp_path_factory.mktemp("reference")
    sweep = load_sweep(write(folder, SMALL))
    run = run_sweep(sweep, folder / "out", workers=2)
    assert run.counts == {"cells": 8, "done": 8, "ok": 8, "failed": 0}
    return folder / "out", (folder / "out" / "cells.csv").read_text()


def test_the_cells_are_the_grid_in_file_order_with_stable_keys(tmp_path):
    sweep = load_sweep(write(tmp_path, SMALL))
    assert [(c.axes["profile"], c.axes["learner"], c.axes["alpha"]) for c in sweep.cells[:4]] == [
        ("mci", "q-learning", 0.03), ("mci", "q-learning", 0.1),
        ("mci", "epsilon-decay", 0.03), ("mci", "epsilon-decay", 0.1)]
    assert sweep.columns == ("profile", "engagement", "learner", "alpha")
    # the same experiment written another way (a grid, not a list of cells) has the same key
    other = load_sweep(write(tmp_path, "settings: {seeds: 12, epochs: 20}\naxes:\n"
                             "  profiles: [moderate]\n  engagement: [high]\n"
                             "  learners: [epsilon-decay]\n  alpha: [0.1]\n", "other.yaml"))
    assert other.cells[0].key == sweep.cells[7].key
    assert len({c.key for c in sweep.cells}) == 8


def test_a_cell_equals_pwdsim_compare_of_that_cell(run, tmp_path, reference):
    folder, _ = reference
    (tmp_path / "exp.yaml").write_text("seeds: 12\nepochs: 20\nalpha: 0.1\n")
    result = run("compare", "moderate", "-e", "high", "--agent", "epsilon-decay",
                 "--experiment", tmp_path / "exp.yaml", "--json")
    assert result.exit_code == 0, result.stderr
    (learner,) = json.loads(result.stdout)["rows"][0]["learners"]
    rows = _rows(folder)
    row = next(r for r in rows if r["profile"] == "moderate" and r["learner"] == "epsilon-decay"
               and r["alpha"] == "0.1")
    for column in ("correct_rate", "regret_mean", "last_return", "median_epoch_optimal"):
        assert float(row[column]) == learner[column], column  # the same float, to the bit
    assert [float(row["regret_low"]), float(row["regret_high"])] == learner["regret_ci"]
    # and pwdsim train's curves end on the same numbers
    result = run("train", "moderate", "-e", "high", "--agent", "epsilon-decay", "--alpha", "0.1",
                 "--seeds", "12", "--epochs", "20", "--json")
    (level,) = json.loads(result.stdout)["levels"]
    assert float(row["regret_mean"]) == level["curves"]["cumulative_regret"]["mean"][-1]
    assert float(row["last_return"]) == level["curves"]["average_return"]["mean"][-1]
    assert float(row["learned_share"]) == level["learned"][0]["share"]


def _rows(folder: Path) -> list[dict[str, str]]:
    from pwdsim.sweep import read_cells

    return read_cells(folder)[1]


def test_dask_on_a_local_cluster_gives_the_same_cells_csv(tmp_path, reference):
    distributed = pytest.importorskip("distributed")
    _, expected = reference
    sweep = load_sweep(write(tmp_path, SMALL))
    seen = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        run = run_sweep(sweep, tmp_path / "out", executor="dask",
                        scheduler=cluster.scheduler_address,
                        progress=lambda done, total, failed, s: seen.append((done, total)))
    assert (tmp_path / "out" / "cells.csv").read_text() == expected
    assert run.counts["ok"] == 8
    assert seen[0] == (0, 8) and seen[-1] == (8, 8) and len(seen) == 9  # a line per cell


def test_a_dask_worker_killed_mid_sweep_does_not_change_the_results(tmp_path, reference):
    distributed = pytest.importorskip("distributed")
    _, expected = reference
    sweep = load_sweep(write(tmp_path, SMALL))
    killed = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())

        def kill_one(done, total, failed, seconds):
            if done == 1 and not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        run = run_sweep(sweep, tmp_path / "out", executor="dask",
                        scheduler=cluster.scheduler_address, progress=kill_one)
    assert killed and run.counts["failed"] == 0, _errors(tmp_path / "out")
    assert (tmp_path / "out" / "cells.csv").read_text() == expected


def _errors(folder: Path) -> list[str]:
    """The ``error`` column of each failed cell of ``folder``'s ``cells.csv`` (what a failed
    assertion shows)."""
    import csv

    with open(folder / "cells.csv", newline="", encoding="utf-8") as f:
        return [row["error"] for row in csv.DictReader(f) if row["status"] != "ok"]


class _Future:
    """A stand-in for a Dask future whose ``result`` raises ``outcome`` when it is an
    exception, and returns it otherwise."""

    def __init__(self, outcome):
        self.outcome = outcome

    def result(self):
        if isinstance(self.outcome, BaseException):
            raise self.outcome
        return self.outcome


class _Client:
    """A stand-in for a Dask client: ``submit`` hands out the next outcome of the cell's
    script (each cell's key names it) and records the keys submitted."""

    def __init__(self, script):
        self.script, self.keys = script, []

    def submit(self, fn, cell, *, key, pure):
        self.keys.append(key)
        return _Future(self.script[cell.key].pop(0))


class _AsCompleted:
    """``distributed.as_completed`` without a cluster: the futures in the order given, and
    those added while iterating after them."""

    def __init__(self, futures):
        self.queue = list(futures)

    def __iter__(self):
        while self.queue:
            yield self.queue.pop(0)

    def add(self, future):
        self.queue.append(future)


def test_a_dask_result_lost_on_its_way_is_sent_again_and_a_cells_own_fault_is_named(
        monkeypatch):
    """The cases a killed worker's timing decides, forced: a lost result (cancelled, or a
    connection closed) is submitted again under a new key, up to ``MAX_ATTEMPTS`` times;
    ``KilledWorker`` fails the cell at once; an exception from the cell itself is recorded
    with its type, not blamed on the worker."""
    distributed = pytest.importorskip("distributed")
    from types import SimpleNamespace

    from distributed.client import FutureCancelledError

    from pwdsim.sweep import execute

    monkeypatch.setattr(distributed, "as_completed", _AsCompleted)
    ok = {"status": "ok"}
    lost = FutureCancelledError("k", reason="lost")
    script = {
        "once": [lost, ok],
        "closed": [OSError("connection closed"), OSError("again"), ok],
        "always": [lost] * execute.MAX_ATTEMPTS,
        "killed": [distributed.KilledWorker("k", "w", 3)],
        "bug": [ZeroDivisionError("division by zero")],
    }
    cells = [SimpleNamespace(index=i, key=k) for i, k in enumerate(script)]
    client, rows = _Client({k: list(v) for k, v in script.items()}), {}
    execute._gather_dask(client, cells, rows.__setitem__)
    assert rows[0] == ok and rows[1] == ok
    assert rows[2]["status"] == "failed" and "lost this cell's result 3 times" in rows[2]["error"]
    assert rows[3]["status"] == "failed" and "KilledWorker" in rows[3]["error"]
    assert "raised ZeroDivisionError: division by zero" in rows[4]["error"]
    # a resubmission never reuses a key: Dask would hand back the lost task again
    assert len(client.keys) == len(set(client.keys)) == 2 + 3 + 3 + 1 + 1
    assert not any(client.script.values())  # every scripted outcome was asked for


def test_a_local_worker_killed_mid_sweep_has_its_cells_rerun(tmp_path, reference, monkeypatch):
    import psutil

    from pwdsim.sim.engine import pool as pool_module

    _, expected = reference
    sweep = load_sweep(write(tmp_path, SMALL))
    pools = []

    class CountingPool(pool_module.Pool):
        def __init__(self, n):
            pools.append(n)
            super().__init__(n)

    monkeypatch.setattr(pool_module, "Pool", CountingPool)
    killed = []

    def kill_one(done, total, failed, seconds):
        if done == 1 and not killed:
            workers = [p for p in psutil.Process().children()
                       if "spawn_main" in " ".join(p.cmdline())]
            workers[0].kill()
            killed.append(workers[0].pid)

    run = run_sweep(sweep, tmp_path / "out", workers=2, progress=kill_one)
    assert killed and run.counts["failed"] == 0
    assert len(pools) == 2  # the broken pool, and the one its cells were sent again to
    assert (tmp_path / "out" / "cells.csv").read_text() == expected


def test_an_interrupted_sweep_resumed_equals_an_uninterrupted_one(tmp_path, reference):
    _, expected = reference
    sweep = load_sweep(write(tmp_path, SMALL))

    def interrupt(done, total, failed, seconds):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, tmp_path / "out", workers=1, progress=interrupt)
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["status"] == "interrupted" and record["counts"]["done"] == 3
    partial = (tmp_path / "out" / "cells.csv").read_text()
    assert partial.count("\n") == 4 and expected.startswith(partial)  # whole rows, in order
    run = run_sweep(sweep, tmp_path / "out", resume=True, workers=2)
    assert (run.kept, run.ran) == (3, 5)
    assert (tmp_path / "out" / "cells.csv").read_text() == expected
    assert json.loads((tmp_path / "out" / "run.json").read_text())["status"] == "finished"
    again = run_sweep(sweep, tmp_path / "out", resume=True)
    assert (again.kept, again.ran) == (8, 0)


def test_ctrl_c_exits_130_and_says_how_to_resume(run, tmp_path, monkeypatch):
    from pwdsim.sweep import execute

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(execute, "run_local", interrupted)
    path = write(tmp_path, SMALL)
    result = run("sweep", path, "--out", tmp_path / "out")
    assert result.exit_code == 130
    assert f"pwdsim sweep {path} --out {tmp_path / 'out'} --resume" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_failing_cell_is_recorded_and_the_rest_goes_on(run, tmp_path):
    path = write(tmp_path, "settings: {seeds: 4, epochs: 3}\naxes:\n"
                 "  profiles: [unimpaired-sessions]\n  learners: [q-learning, thompson]\n")
    result = run("sweep", path, "--out", tmp_path / "out", "--workers", "1", "--json")
    assert result.exit_code == 0, result.stderr
    document = json.loads(result.stdout)
    assert document["counts"] == {"cells": 2, "done": 2, "ok": 1, "failed": 1}
    ok, failed = document["cells"]
    assert ok["status"] == "ok" and ok["learner"] == "q-learning"
    assert failed["status"] == "failed" and failed["correct_rate"] is None
    assert "thompson models the paper's one-step dialogue" in failed["error"]
    table = run("sweep", path, "--out", tmp_path / "out", "--resume")
    assert "1 ok, 1 failed" in table.stdout and "failed: cell 1" in table.stdout
    assert "1 run now, 1 kept from before" in table.stdout  # a failed cell is tried again


def test_a_failed_cell_run_again_takes_its_place_in_cell_order(tmp_path):
    """Cell 0 fails (thompson refuses sessions) and cell 1 succeeds; resumed, cell 0 is run
    again after cell 1 was kept, and ``cells.csv`` still lists cell 0 first: rows are in cell
    order, not in the order they finished."""
    path = write(tmp_path, "settings: {seeds: 4, epochs: 3}\naxes:\n"
                 "  profiles: [unimpaired-sessions]\n  learners: [thompson, q-learning]\n")
    sweep = load_sweep(path)
    first = run_sweep(sweep, tmp_path / "out", workers=1)
    assert first.counts == {"cells": 2, "done": 2, "ok": 1, "failed": 1}
    again = run_sweep(sweep, tmp_path / "out", resume=True, workers=1)
    assert (again.kept, again.ran) == (1, 1)
    rows = (tmp_path / "out" / "cells.csv").read_text().splitlines()[1:]
    assert [row.split(",")[0] for row in rows] == ["0", "1"]
    assert "thompson" in rows[0] and "q-learning" in rows[1]


def test_a_resumed_folder_must_hold_the_same_sweep(run, tmp_path, reference):
    folder, _ = reference
    path = write(tmp_path, SMALL.replace("0.1]", "0.2]"))
    result = run("sweep", path, "--out", folder, "--resume")
    assert result.exit_code == 1 and "another version of sweep.yaml" in result.stderr
    result = run("sweep", write(tmp_path, SMALL, "same.yaml"), "--out", folder)
    assert result.exit_code == 1 and "add --resume" in result.stderr


@pytest.mark.parametrize("text, expected", [
    ("axes:\n  profiles: [mci]\n  alhpa: [0.1]\n",
     ":3:3: error: axes.alhpa: 'alhpa' is not an axis (did you mean 'alpha'?)"),
    ("axes:\n  profiles: [mci]\n  alpha: [0.1,\n    2]\n",
     ":4:5: error: axes.alpha[1]: 2 is out of range: it must be"),
    ("axis:\n  profiles: [mci]\n", ":1:1: error: axis: unknown key 'axis' (did you mean 'axes'?)"),
    ("axes:\n  profiles: [mci]\n  learners: [q-learning, ucb]\n",
     ":3:26: error: axes.learners[1]: 'ucb' is not a learner (did you mean 'ucb1'?)"),
    ("axes:\n  profiles: [mcii]\n", ":2:14: error: axes.profiles[0]: 'mcii': no such file"),
    ("axes:\n  profiles: [mci]\n  epsilon: {from: 0.1, to: 0.2, steps: 1}\n",
     ":3:40: error: axes.epsilon.steps: 1 is out of range: it must be at least 2"),
    ("axes:\n  profiles: [mci]\n  epsilon: {from: 0, to: 0.2, steps: 3, scale: log}\n",
     ":3:12: error: axes.epsilon: a log scale needs from and to above 0"),
    ("axes:\n  profiles:\n    - {profile: mci, perturb: {spread: 0.9, copies: 2}}\n",
     ":3:40: error: axes.profiles[0].perturb.spread: 0.9 is out of range"),
    ("settings: {sedes: 3}\naxes:\n  profiles: [mci]\n",
     ":1:12: error: settings.sedes: 'sedes' is not a setting (did you mean 'seeds'?)"),
    ("axes:\n  profiles: [unimpaired-sessions]\n  engagement: [high]\n",
     ":3:16: error: axes.engagement[0]: profile 'unimpaired-sessions' has sessions"),
    ("cells:\n  - {profile: mci, alpha: 0.1}\naxes:\n  alpha: [0.2]\n",
     ":2:20: error: cells[0].alpha: 'alpha' is an axis under axes: too"),
    ("axes:\n  profiles: [mci\n", ":3:1: error:"),
    ("description: nothing to run\n", "error: no profiles: name them under axes:"),
])
def test_bad_sweep_files_get_line_numbered_errors(run, tmp_path, text, expected):
    path = write(tmp_path, text)
    result = run("sweep", path, "--out", tmp_path / "out")
    assert result.exit_code == 1
    assert f"{path}{expected}" in result.stderr or expected in result.stderr, result.stderr
    if expected.startswith(":"):
        assert f"{path}{expected}" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_a_sweep_of_too_many_cells_needs_yes(run, tmp_path):
    path = write(tmp_path, "axes:\n  profiles: [mci]\n  engagement: [low]\n"
                 "  alpha: {from: 0.01, to: 0.5, steps: 40}\n"
                 "  epsilon: {from: 0.01, to: 0.5, steps: 30}\n")
    result = run("sweep", path, "--out", tmp_path / "out")
    assert result.exit_code == 1
    assert "the sweep has 1,200 cells, more than 1,000" in result.stderr
    assert "--yes" in result.stderr and not (tmp_path / "out").exists()
    with pytest.raises(SettingsError, match="4 cells, more than 3"):
        load_sweep(write(tmp_path, SMALL.replace("epsilon-decay", "ucb1").replace(
            "  alpha: [0.03, 0.1]\n", ""), "four.yaml"), max_cells=3)
    assert len(load_sweep(path, confirm=True).cells) == 1200


def test_perturbed_copies_are_valid_seeded_and_within_the_spread(tmp_path):
    from pwdsim.profiles.check import load_profile
    from pwdsim.sweep.perturb import DECIMALS

    text = ("settings: {seeds: 2, epochs: 2}\naxes:\n  profiles:\n"
            "    - {profile: severe, perturb: {spread: 0.05, copies: COPIES, seed: 7}}\n"
            "  engagement: [low]\n")
    five = load_sweep(write(tmp_path, text.replace("COPIES", "5")))
    three = load_sweep(write(tmp_path, text.replace("COPIES", "3"), "three.yaml"))
    assert [c.axes["copy"] for c in five.cells] == [1, 2, 3, 4, 5]
    # copy i depends on the seed and i only, not on how many copies are made
    assert [c.key for c in five.cells[:3]] == [c.key for c in three.cells]
    assert len({c.key for c in five.cells}) == 5
    severe = load_profile("severe")
    # each copy draws its own rates: no two of the five have the same table
    assert len({tuple(tuple(c.profile.table(lvl)) for lvl in severe.levels)
                for c in five.cells}) == 5
    for cell in five.cells:
        assert cell.base_profile == severe
        for level in severe.levels:
            for mine, theirs in zip(cell.profile.table(level), severe.table(level)):
                for a, b in zip(mine[:2], theirs[:2]):  # relevant, irrelevant
                    assert abs(a - b) <= 0.05 + 0.5 * 10 ** -DECIMALS
    # each copy is what the checker accepts: its recorded text reads back to it
    from pwdsim.sim.run import profile_from_content

    for source in five.sources:
        assert profile_from_content(source.content, source.name) == next(
            c.profile for c in five.cells if c.axes["profile"] == source.name)


def test_plot_sweep_draws_a_heatmap_and_lines(run, tmp_path, reference):
    pytest.importorskip("matplotlib")
    folder, _ = reference
    result = run("plot", "--sweep", folder, "--x", "alpha", "--y", "learner", "--metric",
                 "correct_rate", "--out", tmp_path / "heat.png")
    assert result.exit_code == 0, result.stderr
    assert (tmp_path / "heat.png").read_bytes()[:4] == b"\x89PNG"
    result = run("plot", "--sweep", folder, "--x", "alpha", "--metric", "regret_mean",
                 "--out", tmp_path / "lines.svg")
    assert result.exit_code == 0, result.stderr
    svg = (tmp_path / "lines.svg").read_text()
    assert svg.count("<g id=\"line2d_") >= 4  # a line per profile x learner, and the ticks
    result = run("plot", "--sweep", folder, "--x", "alhpa", "--out", tmp_path / "x.png")
    assert result.exit_code == 1 and "'alhpa' is not an axis of this sweep" in result.stderr


def test_the_heatmap_writes_each_cells_value():
    pytest.importorskip("matplotlib")
    from pwdsim.report.figures_sweep import sweep_figure

    columns = ["cell", "key", "alpha", "epsilon", "status", "correct_rate", "regret_mean",
               "regret_low", "regret_high", "last_return", "median_epoch_optimal", "optimal",
               "base_optimal", "learned", "learned_share", "error"]
    rows = []
    for i, (a, e, rate) in enumerate([("0.1", "0.2", "0.25"), ("0.3", "0.2", "0.5"),
                                      ("0.1", "0.4", "0.75"), ("0.3", "0.4", "1.0")]):
        rows.append({c: "" for c in columns} | {"cell": str(i), "alpha": a, "epsilon": e,
                                                "status": "ok", "correct_rate": rate})
    figure = sweep_figure(rows, columns, x="alpha", y="epsilon", metric="correct_rate")
    (ax,) = [a for a in figure.axes if a.get_title() == "correct rate" or a.images]
    texts = {(round(t.get_position()[0]), round(t.get_position()[1])): t.get_text()
             for t in ax.texts}
    assert texts == {(0, 0): "25%", (1, 0): "50%", (0, 1): "75%", (1, 1): "100%"}


def test_engagement_all_expands_into_each_level_in_place(tmp_path):
    sweep = load_sweep(write(tmp_path, "axes:\n  profiles: [mci, unimpaired-sessions]\n"
                             "  engagement: [all]\n  learners: [q-learning, ucb1]\n"))
    assert [(c.axes["profile"], c.engagement, c.axes["learner"]) for c in sweep.cells] == [
        ("mci", level, learner) for level in ("high", "medium", "low")
        for learner in ("q-learning", "ucb1")] + [
        ("unimpaired-sessions", "session", learner) for learner in ("q-learning", "ucb1")]


def test_parquet_holds_the_same_table_when_pyarrow_is_installed(reference):
    pq = pytest.importorskip("pyarrow.parquet")
    folder, expected = reference
    table = pq.read_table(folder / "cells.parquet")
    assert table.num_rows == expected.count("\n") - 1
    assert table.column_names == expected.splitlines()[0].split(",")


def test_plot_sweep_of_a_folder_that_is_not_a_sweep_is_one_clear_line(run, tmp_path):
    missing = run("plot", "--sweep", tmp_path / "nope", "--x", "alpha", "--metric",
                  "correct_rate", "--out", tmp_path / "f.png")
    assert missing.exit_code == 1 and "nope: no such folder; give a folder written by " \
        "`pwdsim sweep`" in missing.stderr
    empty = run("plot", "--sweep", tmp_path, "--x", "alpha", "--metric", "correct_rate",
                "--out", tmp_path / "f.png")
    assert empty.exit_code == 1 and "cells.csv: no such file" in empty.stderr
    (tmp_path / "cells.csv").write_text("a,b\n1,2\n")
    other = run("plot", "--sweep", tmp_path, "--x", "alpha", "--metric", "correct_rate",
                "--out", tmp_path / "f.png")
    assert other.exit_code == 1 and "not a sweep's cells.csv" in other.stderr


def test_a_range_is_spaced_as_its_scale_says():
    """Three values from 0.01 to 1: evenly spaced in logarithm they are the decades 0.01, 0.1
    and 1 exactly; evenly spaced they are 0.01, 0.505 and 1 (the midpoint), each rounded to 6
    significant digits."""
    from pwdsim.sweep.spec import Range

    assert Range.model_validate({"from": 0.01, "to": 1, "steps": 3, "scale": "log"}).values() == [
        0.01, 0.1, 1.0]
    assert Range.model_validate({"from": 0.01, "to": 1, "steps": 3}).values() == [
        0.01, 0.505, 1.0]
    assert Range.model_validate({"from": 1, "to": 1000, "steps": 4, "scale": "log"}).values() == [
        1.0, 10.0, 100.0, 1000.0]


def test_a_sweep_folder_in_use_is_refused_and_a_dead_sweeps_record_is_settled(
        tmp_path, monkeypatch):
    """While one sweep holds its folder, a second (a resume started twice) is refused with one
    line instead of overwriting its rows and deleting its temporary files; a record a killed
    sweep left saying "running" says "interrupted" at the next open, and never while the
    folder's sweep is alive."""
    from pwdsim.errors import ResultsError
    from pwdsim.sweep import store as store_module

    monkeypatch.setattr(store_module, "HOLD_TRIES", 2)
    sweep = load_sweep(write(tmp_path, SMALL))
    first = store_module.Store(tmp_path / "out", sweep, argv=[], executor="local")
    first.open(resume=False)
    live = tmp_path / "out" / ".cells.csv.abcdefgh.tmp"  # as a live sweep's write_atomic has it
    live.write_text("")
    second = store_module.Store(tmp_path / "out", sweep, argv=[], executor="local")
    with pytest.raises(ResultsError, match="in use by another pwdsim sweep"):
        second.open(resume=True)
    assert live.exists()
    store_module.settle(tmp_path / "out")  # the sweep is alive: its record stays "running"
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["status"] == "running"
    first._release()  # as the death of its process releases it
    store_module.settle(tmp_path / "out")
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["status"] == "interrupted"
    # resuming now holds it, and says "running" again until it closes
    assert second.open(resume=True) == 0 and not live.exists()
    assert json.loads((tmp_path / "out" / "run.json").read_text())["status"] == "running"
    second.close("finished")
    store_module.settle(tmp_path / "out")  # only a "running" record is a dead sweep's
    assert json.loads((tmp_path / "out" / "run.json").read_text())["status"] == "finished"
