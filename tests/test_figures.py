"""The figures (the paper's Fig. 3 over replicas) and pwdsim plot (the terminal sparkline,
which needs no matplotlib, is tested in test_sparkline.py)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from conftest import ROOT

import pwdsim
from pwdsim.sim.run import profile_source, run_experiment

pytest.importorskip("matplotlib")

from pwdsim.report.figures import FIG3_METRICS, learning_curves  # noqa: E402

TINY = ("--seeds", "3", "--epochs", "4", "--episodes-per-epoch", "5", "--quiet")
USERS = ("unimpaired", "mci", "moderate", "severe")


@pytest.fixture(scope="module")
def grid_run():
    """Four users at every level, Q-learning and random: what ``plot --all`` trains."""
    settings = pwdsim.Settings(seeds=3, epochs=5, episodes_per_epoch=6)
    return run_experiment([profile_source(u) for u in USERS], settings,
                          agents=["q-learning", "random"])


def _gids(ax, prefix: str) -> list[str]:
    artists = [*ax.lines, *ax.collections]
    return sorted(a.get_gid() for a in artists if (a.get_gid() or "").startswith(prefix))


def test_the_figure_is_the_papers_3_by_3_grid_with_a_line_per_user_and_learner(grid_run):
    figure = learning_curves(grid_run.results)
    axes = np.array(figure.axes).reshape(3, 3)
    expected = sorted(f"curve:{u}:{a}" for u in USERS for a in ("q-learning", "random"))
    for row, level in enumerate(("high", "medium", "low")):
        assert axes[row, 0].get_ylabel().startswith(f"{level} engagement")
        for col in range(len(FIG3_METRICS)):
            ax = axes[row, col]
            assert _gids(ax, "curve:") == expected
            assert _gids(ax, "band:") == sorted(g.replace("curve:", "band:") for g in expected)
            optimum = _gids(ax, "optimum:")
            assert optimum == (sorted(f"optimum:{u}" for u in USERS) if col < 2 else [])
            assert ax.get_ylabel()
            assert ax.get_xlabel() == ("epoch" if row == 2 else "")
            assert bool(ax.get_title()) == (row == 0)
    styles = {line.get_gid(): line.get_linestyle() for line in axes[0, 0].lines if line.get_gid()}
    assert styles["curve:mci:q-learning"] == "-" and styles["curve:mci:random"] == "--"
    colours = {line.get_gid(): line.get_color() for line in axes[0, 0].lines if line.get_gid()}
    assert colours["curve:mci:q-learning"] == colours["curve:mci:random"]
    assert len({colours[f"curve:{u}:random"] for u in USERS}) == 4, "one colour per user"
    assert "unimpaired, mci, moderate, severe" in figure.get_suptitle()
    legend = [t.get_text() for t in figure.legends[0].get_texts()]
    assert legend[:6] == [*USERS, "q-learning", "random"]


def test_the_curve_is_the_mean_and_the_optimum_is_v_star(grid_run):
    figure = learning_curves(grid_run.results)
    ax = np.array(figure.axes).reshape(3, 3)[2, 1]  # low engagement, V(Question)
    level = grid_run.result("moderate", "q-learning").levels[2]
    (curve,) = [ln for ln in ax.lines if ln.get_gid() == "curve:moderate:q-learning"]
    assert np.array_equal(curve.get_ydata(), level.curves["v_question"].mean)
    (optimum,) = [ln for ln in ax.lines if ln.get_gid() == "optimum:moderate"]
    assert optimum.get_ydata()[0] == level.solution.v_star


def test_one_level_is_one_row_of_panels():
    settings = pwdsim.Settings(seeds=2, epochs=3, episodes_per_epoch=4)
    ran = run_experiment([profile_source("moderate")], settings, agents=["q-learning", "random"],
                         engagement="low")
    figure = learning_curves(ran.results)
    assert len(figure.axes) == 3
    assert figure.axes[0].get_ylabel().startswith("low engagement")


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml"), (".pdf", b"%PDF")])
def test_plot_writes_the_format_its_extension_names(run, tmp_path, suffix, magic):
    out = tmp_path / f"fig{suffix}"
    result = run("plot", "severe", "-e", "high", *TINY, "--out", out)
    assert result.exit_code == 0, result.stderr
    assert out.read_bytes().startswith(magic)
    again = run("plot", "severe", "-e", "high", *TINY, "--out", out)
    assert again.exit_code == 1 and "--force" in again.stderr
    assert run("plot", "severe", "-e", "high", *TINY, "--out", out, "--force").exit_code == 0


def test_plot_into_a_folder_writes_the_figure_and_the_result_files(run, tmp_path):
    out = tmp_path / "fig3"
    result = run("plot", "mci", "severe", "-e", "medium", *TINY, "--agent", "random", "--out", out)
    assert result.exit_code == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        "figure.pdf", "figure.png", "metrics.csv", "policy.csv", "run.json", "summary.json"]
    record = json.loads((out / "run.json").read_text())
    assert record["agents"] == ["random"] and [p["name"] for p in record["profiles"]] == ["mci", "severe"]
    assert run("rerun", out, "--quiet").exit_code == 0


def test_plot_refuses_an_unknown_figure_format_before_training(run, tmp_path):
    result = run("plot", "severe", "--out", tmp_path / "fig.jpg")
    assert result.exit_code == 1
    assert "give a file ending in .png, .svg or .pdf" in result.stderr


def test_without_matplotlib_plot_says_the_install_command(run, tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    monkeypatch.chdir(ROOT)  # in a clone: pwdsim is not on the package index
    result = run("plot", "severe", "--out", tmp_path / "fig.png")
    assert result.exit_code == 1
    assert "install it with: pip install '.[plot]'" in result.stderr
    assert isinstance(result.exception, SystemExit), repr(result.exception)  # not a crash
    assert result.stderr.count("\n") == 1 and not (tmp_path / "fig.png").exists()
