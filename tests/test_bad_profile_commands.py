"""Every face that simulates refuses a profile that ``pwdsim validate`` rejects: exit 1 with the
``FILE:LINE:COL:`` line of the mistake, and nothing simulated or solved.

Two kinds of mistake: a rule the numbers break (difficulty order; the YAML itself is fine), and
a file that is not valid YAML. A tripwire on the model compiler and the trainer records any
call, so a command that let a bad profile through is caught even if it then failed some
other way.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest
from conftest import ROOT

import pwdsim.sim.experiment
import pwdsim.sim.model.mdp
import pwdsim.sim.exact.solve

#: The built-in moderate user with its high-engagement moderate row breaking the difficulty
#: order (0.75 relevant after 0.7 for easy questions), on line 10, column 27.
RULE_BROKEN = (ROOT / "users" / "moderate.yaml").read_text(encoding="utf-8").replace(
    "moderate:  {relevant: 0.63, irrelevant: 0.22, none: 0.15}",
    "moderate:  {relevant: 0.75, irrelevant: 0.1, none: 0.15}",
).replace("name: moderate", "name: broken")
RULE_WHERE = ":10:27: error: responses.high.moderate.relevant:"

#: A file whose YAML breaks: a flow mapping opened on line 3 and never closed, which the
#: parser finds at the end of the file (line 4, column 1).
SYNTAX_BROKEN = "name: broken\ncognition: moderate\nresponses: {high: {easy: {relevant: 0.7\n"
SYNTAX_WHERE = ":4:1: error: YAML syntax error"

TINY = ("--seeds", "2", "--epochs", "2", "--episodes-per-epoch", "3", "--quiet")


@pytest.fixture
def tripwire(monkeypatch):
    """A list that records every attempt to compile a model or train."""
    calls: list[str] = []

    def trip(name):
        def tripped(*args, **kwargs):
            calls.append(name)
            raise AssertionError(f"{name} ran on a profile that validate rejects")
        return tripped

    for module in (pwdsim.sim.model.mdp, pwdsim.sim.experiment, pwdsim.sim.exact.solve):
        monkeypatch.setattr(module, "compile_model", trip("compile_model"))
    monkeypatch.setattr(pwdsim.sim.experiment, "train", trip("train"))
    return calls


COMMANDS = {
    "train": lambda p, out: ("train", p, *TINY),
    "train --out": lambda p, out: ("train", p, *TINY, "--out", out),
    "solve": lambda p, out: ("solve", p),
    "table": lambda p, out: ("table", p, "--seeds", "2", "--quiet"),
    "compare": lambda p, out: ("compare", p, *TINY, "--agents", "q-learning,random"),
    "plot": lambda p, out: ("plot", p, *TINY, "--out", out / "f.png"),
}


@pytest.mark.parametrize("text, where", [(RULE_BROKEN, RULE_WHERE), (SYNTAX_BROKEN, SYNTAX_WHERE)],
                         ids=["rule", "syntax"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_simulating_command_refuses_a_bad_profile(run, write, tmp_path, tripwire, command,
                                                    text, where):
    if command == "plot":
        pytest.importorskip("matplotlib")
    path = write(text, "broken.yaml")
    out = tmp_path / "out"
    result = run(*COMMANDS[command](path, out))
    assert result.exit_code == 1, result.output
    assert f"{path}{where}" in result.stderr
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert tripwire == []
    assert not out.exists()


def test_validate_rejects_the_same_profile(run, write):
    """The reference the commands above agree with."""
    path = write(RULE_BROKEN, "broken.yaml")
    result = run("validate", path)
    assert result.exit_code == 1
    assert f"{path}{RULE_WHERE}" in result.stderr


def test_rerun_refuses_a_record_whose_profile_breaks_a_rule(run, tmp_path):
    """A hand-edited run.json whose profile text (hash fixed up) breaks a rule: exit 1 with
    the line inside the recorded text, and no replay."""
    out = tmp_path / "run"
    assert run("train", "moderate", "--engagement", "high", *TINY, "--out", out).exit_code == 0
    record_path = out / "run.json"
    record = json.loads(record_path.read_text(encoding="utf-8"))
    record["profiles"][0]["content"] = RULE_BROKEN.replace("name: broken", "name: moderate")
    record["profiles"][0]["sha256"] = hashlib.sha256(
        record["profiles"][0]["content"].encode("utf-8")).hexdigest()
    record_path.write_text(json.dumps(record), encoding="utf-8")
    before = (out / "metrics.csv").read_bytes()
    result = run("rerun", out, "--quiet")
    assert result.exit_code == 1
    assert "[profiles.0.content]" + RULE_WHERE in result.stderr
    assert (out / "metrics.csv").read_bytes() == before


@pytest.mark.parametrize("text, where", [(RULE_BROKEN, RULE_WHERE), (SYNTAX_BROKEN, SYNTAX_WHERE)],
                         ids=["rule", "syntax"])
def test_gymnasium_make_refuses_a_bad_profile(write, text, where):
    gymnasium = pytest.importorskip("gymnasium")
    import pwdsim.gym  # noqa: F401  (registers the environment)
    from pwdsim.errors import ProfileError

    path = write(text, "broken.yaml")
    with pytest.raises(ProfileError) as caught:
        gymnasium.make("pwdsim/RepetitiveQuestion-v0", profile=str(path), engagement="high")
    assert any(line.startswith(f"{path}{where}") for line in caught.value.lines())


def test_the_python_api_refuses_a_bad_profile(write):
    import pwdsim
    from pwdsim.errors import ProfileError

    path = write(RULE_BROKEN, "broken.yaml")
    with pytest.raises(ProfileError) as caught:
        pwdsim.load_profile(Path(path))
    assert any(line.startswith(f"{path}{RULE_WHERE}") for line in caught.value.lines())
