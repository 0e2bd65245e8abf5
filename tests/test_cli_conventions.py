"""The command line's conventions, as users of pip, ruff or sqlite-utils expect them: -h and -V,
one way to choose learners, plain metavars and whole summaries in the help, tables that keep a
policy such as ``[1.0, D]`` on one line, one spelling of the engagement levels, a legend of the
notation, built-in experiments by name, and install commands that work from a clone."""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Annotated

import pytest
import typer
from conftest import ROOT
from rich.console import Console, Group
from typer.testing import CliRunner

import pwdsim
from pwdsim import errors
from pwdsim.cli.app import _App, app
from pwdsim.report.notation import PolicyText, policy_legend
from pwdsim.sim.learners import LEARNER_NAMES

COMMANDS = sorted(info.name or info.callback.__name__ for info in app.registered_commands)
TINY = ("--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "5", "--quiet")
#: A policy split across lines leaves ``[1.0,`` without its ``D]`` on the same line.
BROKEN_POLICY = re.compile(r"\[\d\.\d,(?! [EMD]\])")


def _flat(text: str) -> str:
    return " ".join(text.split())


# ---- -h, -V ----------------------------------------------------------------------------------


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_h_is_help(run, command):
    args = [command] if command else []
    short, long = run(*args, "-h"), run(*args, "--help")
    assert short.exit_code == long.exit_code == 0
    assert short.stdout == long.stdout and "Usage: pwdsim" in short.stdout
    assert "-h, --help" in short.stdout


def test_capital_v_is_version(run):
    result = run("-V")
    assert result.exit_code == 0 and result.stdout == f"pwdsim {pwdsim.__version__}\n"


# ---- the help's words --------------------------------------------------------------------------


@pytest.mark.parametrize("command", COMMANDS)
def test_help_shows_plain_metavars(run, monkeypatch, command):
    monkeypatch.setenv("COLUMNS", "80")
    text = run(command, "-h").stdout
    assert not re.search(r"<[a-z\[\]|, ]+>|\{[a-z_]+\}", text), text


@pytest.mark.parametrize("command, usage, shown", [
    ("train", "pwdsim train [OPTIONS] PROFILE",
     ["--seeds N", "--epsilon X", "--experiment FILE", "--out DIR", "--agent, --agents NAME",
      "-e, --engagement LEVEL", "  PROFILE  "]),
    ("table", "pwdsim table [OPTIONS] [PROFILE]...", ["--agent, --agents NAME", "PROFILE..."]),
    ("compare", "pwdsim compare [OPTIONS] [PROFILE]...", ["--agent, --agents NAME", "--workers N"]),
    ("plot", "pwdsim plot [OPTIONS] [PROFILE]...",
     ["--out PATH", "--title TEXT", "--agent, --agents NAME"]),
    ("new", "pwdsim new [OPTIONS] NAME", ["--from PROFILE", "--out FILE"]),
    ("rerun", "pwdsim rerun [OPTIONS] DIR", ["--workers N"]),
    ("solve", "pwdsim solve [OPTIONS] PROFILE", ["--experiment FILE"]),
])
def test_usage_lines_and_options_name_what_they_take(run, monkeypatch, command, usage, shown):
    monkeypatch.setenv("COLUMNS", "80")
    text = run(command, "-h").stdout
    assert text.splitlines()[0] == f"Usage: {usage}"
    for fragment in shown:
        assert fragment in text, fragment


def test_the_command_summaries_are_whole_sentences_on_one_line(run, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    text = run("-h").stdout
    listing = text.split("Commands:\n", 1)[1].splitlines()
    rows = {line.split()[0]: line.split(None, 1)[1] for line in listing if line.startswith("  ")
            and not line.startswith("   ")}
    assert sorted(rows) == COMMANDS
    assert all(line.startswith("  ") and not line.startswith("   ") for line in listing if line)
    for info in app.registered_commands:
        name = info.name or info.callback.__name__
        summary = info.short_help or info.callback.__doc__.strip().split("\n\n")[0]
        assert rows[name] == _flat(summary), name
        assert rows[name].endswith(".") and not rows[name].endswith("...")
    assert rows["plot"].startswith("Draw the paper's Fig. 3")


def test_an_option_without_a_metavar_gets_a_plain_one():
    """A command added later without metavars still shows N, X, PATH, TEXT, not <int>."""
    demo = _App(rich_markup_mode=None, add_completion=False)

    @demo.command()
    def go(count: Annotated[int, typer.Option("--count")] = 1, rate: float = 0.5,
           where: Path = Path("."), name: str = "x",
           tags: Annotated[list[str] | None, typer.Option()] = None, loud: bool = False) -> None:
        """Go."""

    @demo.command()
    def stop() -> None:
        """Stop."""

    text = CliRunner().invoke(demo, ["go", "--help"], env={"COLUMNS": "80"}).stdout
    for shown in ("--count N", "--rate X", "--where PATH", "--name TEXT", "--tags TEXT"):
        assert shown in text, shown
    assert "<" not in text and re.search(r"--loud / --no-loud +\[default", text)  # a flag: none


def test_a_summary_is_never_cut_at_its_first_period():
    """What a command without short_help shows: its docstring's first paragraph, whole."""
    from pwdsim.cli.app import _PlainHelp

    command = _PlainHelp("x", help="Draw the paper's Fig. 3: learning curves per engagement "
                         "level, mean and 95% band.\n\nMore detail.")
    assert command.get_short_help_str(45) == ("Draw the paper's Fig. 3: learning curves per "
                                              "engagement level, mean and 95% band.")


# ---- choosing learners -------------------------------------------------------------------------


@pytest.mark.parametrize("given", [("--agent", "random", "--agent", "ucb1,sarsa"),
                                   ("--agent", "random,ucb1", "--agent", "sarsa,random"),
                                   ("--agents", "random,ucb1,sarsa")])
def test_compare_takes_agent_repeated_or_comma_separated(run, given):
    result = run("compare", "mci", "-e", "high", *given, *TINY, "--json")
    assert result.exit_code == 0, result.stderr
    learners = json.loads(result.stdout)["rows"][0]["learners"]
    assert [e["agent"] for e in learners] == ["random", "ucb1", "sarsa"]


@pytest.mark.parametrize("command", ["train", "table"])
@pytest.mark.parametrize("given", [("--agent", "q-learning,random"),
                                   ("--agent", "q-learning", "--agent", "random")])
def test_train_and_table_refuse_several_learners_pointing_to_compare(run, command, given):
    result = run(command, "moderate", *given, "--seeds", "2", "--quiet")
    assert result.exit_code == 2
    assert "runs one learner" in result.stderr
    assert "pwdsim compare PROFILE --agent q-learning,random" in _flat(result.stderr)


@pytest.mark.parametrize("command", ["train", "table"])
def test_train_and_table_take_one_learner_by_either_spelling(run, command):
    for option in ("--agent", "--agents"):
        result = run(command, "severe", option, "random", "--seeds", "2", "--quiet", "--json")
        assert result.exit_code == 0, result.stderr
        assert json.loads(result.stdout)["agent"] == "random"


@pytest.mark.parametrize("args", [
    ("train", "moderate", "--agent", "q-lerning"),
    ("table", "moderate", "--agent", "q-lerning"),
    ("compare", "moderate", "--agent", "random,q-lerning"),
    ("plot", "moderate", "--agent", "random", "--agent", "q-lerning", "--out", "never.png"),
])
def test_an_unknown_learner_is_named_with_every_learner(run, tmp_path, monkeypatch, args):
    if args[0] == "plot":
        pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    result = run(*args, "--quiet")
    assert result.exit_code == 1, result.output
    line = _flat(result.stderr)
    assert "--agent: 'q-lerning' is not a learner (did you mean 'q-learning'?)" in line
    assert ", ".join(LEARNER_NAMES) in line and "Traceback" not in result.output
    assert not (tmp_path / "never.png").exists()


def test_plot_takes_comma_separated_learners(run, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig"
    result = run("plot", "severe", "-e", "low", "--agent", "random,q-learning", *TINY, "--out", out)
    assert result.exit_code == 0, result.stderr
    assert json.loads((out / "run.json").read_text())["agents"] == ["random", "q-learning"]


# ---- tables in a pipe, at 80 columns -------------------------------------------------------------


def test_policy_text_never_splits_a_policy_at_any_width():
    text = ("exact optimum [1.0, D] (V* = 2.5500); learned [0.7, D] 33% · [1.0, E] 33% · "
            "[1.0, M] 33%; and [0.1, E], [0.4, M]\n✗ optimum [1.0, D]")
    for width in range(10, 81):  # from the widest word, "[0.1, E],", up
        console = Console(file=io.StringIO(), width=width, color_system=None)
        console.print(Group(PolicyText(text)))
        out = console.file.getvalue()
        assert not BROKEN_POLICY.search(out), (width, out)
        assert all(len(line) <= width for line in out.splitlines()), width
        assert _flat(out) == _flat(text)  # nothing lost, nothing added


def test_policy_text_folds_a_word_wider_than_the_line():
    console = Console(file=io.StringIO(), width=10, color_system=None)
    console.print(Group(PolicyText("abcdefghijklmnopqrstuvwxyz [1.0, D]")))
    lines = [line.rstrip() for line in console.file.getvalue().splitlines()]
    assert lines == ["abcdefghij", "klmnopqrst", "uvwxyz", "[1.0, D]"]


@pytest.mark.parametrize("args", [
    ("train", "mci", *TINY),
    ("table", "--all", "--seeds", "1", "--quiet"),
    ("compare", "moderate", "--agent", "q-learning,random,thompson-structured", *TINY),
    ("solve", "severe"),
])
def test_command_output_in_a_pipe_keeps_policies_whole(run, args):
    result = run(*args)  # the runner's stdout is a pipe: rich draws at 80 columns
    assert result.exit_code == 0, result.stderr
    assert re.search(r"\[\d\.\d, [EMD]\]", result.stdout)
    assert not BROKEN_POLICY.search(result.stdout), result.stdout
    assert max(len(line) for line in result.stdout.splitlines()) <= 80


@pytest.fixture(scope="module")
def one_replica():
    """Runs of one replica of two short epochs: learned policies that are often not optimal,
    so that Table VI's cells hold the long ``✗ optimum [1.0, D]`` lines."""
    from pwdsim.sim.run import profile_source, run_experiment

    sources = [profile_source(u) for u in ("unimpaired", "mci", "moderate", "severe")]
    settings = pwdsim.Settings(seeds=1, epochs=2, episodes_per_epoch=5)
    return run_experiment(sources, settings, agents=["q-learning", "random"]), sources


@pytest.mark.parametrize("width", [60, 70, 80])
def test_renderables_at_narrow_widths_keep_policies_whole(one_replica, width):
    from pwdsim.report.compare import compare_view
    from pwdsim.report.runs import policy_table, training_view
    from pwdsim.sim.compare import comparison_of

    run, sources = one_replica
    q_learning = [r for r in run.results if r.agent == "q-learning"]
    views = [policy_table(q_learning, [s.profile for s in sources]), training_view(q_learning[1]),
             compare_view(comparison_of(run))]
    shown = []
    for view in views:
        console = Console(file=io.StringIO(), width=width, color_system=None)
        console.print(view)
        shown.append(console.file.getvalue())
        assert re.search(r"\[\d\.\d, [EMD]\]", shown[-1])
        assert not BROKEN_POLICY.search(shown[-1]), shown[-1]
    assert "✗ optimum" in shown[0]  # a cell of Table VI with its longest line


# ---- engagement levels, the legend ------------------------------------------------------------


def test_the_table_writes_engagement_levels_as_everything_else_does(run):
    result = run("table", "moderate", "--seeds", "1", "--quiet")
    assert result.exit_code == 0, result.stderr
    rows = [line.split("│")[1].strip() for line in result.stdout.splitlines()
            if line.startswith("│") and line.split("│")[1].strip()]
    assert rows == ["high", "medium", "low"]
    assert not re.search(r"\b(High|Medium|Low)\b", result.stdout)


@pytest.mark.parametrize("args", [
    ("train", "mci", "-e", "high", *TINY),
    ("compare", "mci", "-e", "high", "--agent", "random,ucb1", *TINY),
    ("table", "mci", "--seeds", "1", "--quiet"),
])
def test_train_compare_and_table_explain_the_notation_once(run, args):
    result = run(*args)
    assert result.exit_code == 0, result.stderr
    assert _flat(result.stdout).count(_flat(policy_legend())) == 1
    assert "E easy, M moderate, D difficult" in policy_legend()


# ---- built-in experiments ---------------------------------------------------------------------


def test_load_settings_takes_a_built_in_experiments_name():
    assert pwdsim.load_settings("paper") == pwdsim.Settings()
    assert pwdsim.load_settings("paper", seeds=3).seeds == 3


@pytest.mark.parametrize("args", [
    ("solve", "mci", "-e", "low"),
    ("train", "mci", "-e", "low", *TINY),
    ("table", "severe", "--seeds", "1", "--quiet"),
    ("compare", "mci", "-e", "low", "--agent", "random", *TINY),
    ("plot", "mci", "-e", "low", *TINY, "--out", "fig.png"),
])
def test_every_command_takes_experiment_paper(run, tmp_path, monkeypatch, args):
    if args[0] == "plot":
        pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)  # no file called "paper" here
    result = run(*args, "--experiment", "paper")
    assert result.exit_code == 0, result.stderr
    missing = run(*args, "--experiment", "papr")
    assert missing.exit_code == 1
    assert ("error: --experiment: 'papr' is neither a file nor a built-in experiment (did you "
            "mean 'paper'?)") in missing.stderr
    assert "one of: paper" in missing.stderr


def test_a_file_called_like_a_built_in_experiment_is_the_file(run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "paper").write_text("seeds: 2\nepochs: 2\nepisodes_per_epoch: 5\n")
    result = run("train", "severe", "-e", "low", "--experiment", "paper", "--quiet", "--json")
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout)["settings"]["epochs"] == 2


# ---- the install commands of the extras ----------------------------------------------------------


@pytest.fixture
def no_matplotlib(monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError


def test_without_matplotlib_a_clone_is_told_to_install_its_extra(run, tmp_path, monkeypatch,
                                                                  no_matplotlib):
    monkeypatch.chdir(ROOT)
    result = run("plot", "severe", "--out", tmp_path / "fig.png")
    assert result.exit_code == 1
    assert result.stderr.strip().endswith("install it with: pip install '.[plot]'")
    monkeypatch.chdir(tmp_path)  # elsewhere: the command names the clone
    result = run("plot", "severe", "--out", tmp_path / "fig.png")
    assert result.exit_code == 1
    assert f"pip install '{ROOT.resolve()}[plot]'" in result.stderr


def test_outside_a_source_tree_the_command_names_the_extras_requirements(run, tmp_path,
                                                                         monkeypatch, no_matplotlib):
    monkeypatch.setattr(errors, "_source_tree", lambda: None)
    result = run("plot", "severe", "--out", tmp_path / "fig.png")
    assert result.exit_code == 1
    assert "pip install 'matplotlib>=3.8'" in result.stderr and "pwdsim[plot]" not in result.stderr


def test_an_install_from_a_local_folder_is_found_by_its_direct_url(tmp_path, monkeypatch):
    """pip install . copies the package into site-packages: no pyproject.toml beside it, but
    the record of where it came from names the clone."""
    tree = tmp_path / "clone"
    tree.mkdir()
    (tree / "pyproject.toml").write_text('[project]\nname = "pwdsim"\n')
    other = tmp_path / "other"
    other.mkdir()
    (other / "pyproject.toml").write_text('[project]\nname = "something-else"\n')

    class Installed:
        requires = ("numpy>=1.26", "gymnasium<2,>=1.0; extra == 'gym'", "scipy; extra == 'test'")

        def __init__(self, folder):
            self.folder = folder

        def read_text(self, name):
            assert name == "direct_url.json"
            return json.dumps({"url": self.folder.as_uri(), "dir_info": {}})

    monkeypatch.setattr(errors, "__file__", str(tmp_path / "site-packages" / "pwdsim" / "errors.py"))
    monkeypatch.chdir(tmp_path)
    import importlib.metadata

    monkeypatch.setattr(importlib.metadata, "distribution", lambda name: Installed(tree))
    assert errors.install_command("plot") == f"pip install '{tree.resolve()}[plot]'"
    monkeypatch.chdir(tree)
    assert errors.install_command("gym") == "pip install '.[gym]'"
    monkeypatch.setattr(importlib.metadata, "distribution", lambda name: Installed(other))
    assert errors.install_command("gym") == "pip install 'gymnasium<2,>=1.0'"


def test_without_gymnasium_elsewhere_the_import_names_the_clone(tmp_path):
    code = "import sys; sys.modules['gymnasium'] = None; import pwdsim.gym"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120, check=False)
    assert done.returncode == 1
    assert f"install it with pip install '{ROOT.resolve()}[gym]'" in done.stderr
