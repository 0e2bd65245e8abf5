"""Learners own their hyperparameters: each learner's model (``pwdsim.sim.learners.*_args``)
composed into ``Settings``; the registry choosing the kernel and naming the session learners;
and nothing a user wrote before changed meaning: today's experiment files, the options, the
errors and the records written before give the same settings and replay identically."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
from conftest import ROOT
from pydantic import Field

import pwdsim
from pwdsim.errors import SettingsError
from pwdsim.sim import settings as settings_module
from pwdsim.sim.engine import replicas
from pwdsim.sim.jobs import make_job
from pwdsim.sim.learners import LEARNERS, args_models, names_for
from pwdsim.sim.learners.args import Args
from pwdsim.sim.model.mdp import compile_model
from pwdsim.sim.experiment import session_model
from pwdsim.sim.settings import Settings

#: Written by the code before the learners owned their settings (main at 167c25e, where
#: ``Settings`` held every learner's fields itself): ``settings.json`` by ``settings_record``
#: below, ``run-ucb`` by ``pwdsim train moderate -e high --experiment ucb.yaml`` (ucb-discounted,
#: ``ucb_c: 1.5``, ``ucb_discount: 0.99``, 2 x 3 x 5), ``run-q`` by ``pwdsim train moderate -e
#: high --seeds 2 --epochs 3 --episodes-per-epoch 5 --alpha 0.05 --epsilon 0.2``.
BEFORE = Path(__file__).parent / "data" / "before-learner-settings"


def settings_record(root: Path) -> dict:
    """What settings the experiment files of ``root``, options, ``Settings(...)`` keywords and
    mistakes give: their ``model_dump(mode="json")``, and each mistake's lines."""
    from pwdsim.sim.settings_file import load_settings
    from pwdsim.sweep.spec import parse_sweep

    out = {"defaults": Settings().model_dump(mode="json")}
    for path in sorted((root / "experiments").glob("*.yaml")):
        if path.stem.startswith("sweep-"):
            spec = parse_sweep(path)
            out[path.name] = {"settings": spec.settings.model_dump(mode="json"),
                              "axes": {k: [v.value for v in vs] for k, vs in spec.axes.items()
                                       if k not in ("profile", "profiles")}}
        else:
            out[path.name] = load_settings(path).model_dump(mode="json")
    out["paper --alpha 0.05 --epsilon 0.2 --agent sarsa"] = load_settings(
        "paper", alpha=0.05, epsilon=0.2, agent="sarsa").model_dump(mode="json")
    kw = dict(agent="thompson", thompson_exact_below=0, thompson_prior=2.0, ucb_c=1.0,
              ucb_discount=0.99, epsilon_decay_scale=10.0, psrl_grid=4, psrl_sweeps=0)
    out["Settings(**kw)"] = Settings(**kw).model_dump(mode="json")
    errors = {}
    for name, given in {"--epsilon 2": dict(epsilon=2.0), "--alpha 0": dict(alpha=0.0)}.items():
        try:
            load_settings(**given)
        except SettingsError as exc:
            errors[name] = exc.lines()
    bad = BEFORE / "bad-experiment.yaml"
    try:
        load_settings(bad)
    except SettingsError as exc:
        errors["bad-experiment.yaml"] = [line.replace(str(bad), "bad-experiment.yaml")
                                         for line in exc.lines()]
    out["errors"] = errors
    return out


#: Settings added after the fixture was written, with the value that means "as before".
ADDED_SINCE = {"advice": None, "psrl_readings": "given", "psrl_reading_strength": 10.0}


def _without_added(record):
    """``record`` without the settings of ``ADDED_SINCE`` where they hold their "as before"
    value (anywhere in it); one that holds another value stays, and fails the comparison."""
    if isinstance(record, dict):
        return {k: _without_added(v) for k, v in record.items()
                if not (k in ADDED_SINCE and v == ADDED_SINCE[k])}
    if isinstance(record, list):
        return [_without_added(v) for v in record]
    return record


def test_todays_files_options_and_mistakes_mean_what_they_meant():
    """Every experiment and sweep file shipped, ``--alpha``/``--epsilon``/``--agent``, the
    ``Settings(...)`` keywords of every learner and five mistakes in learners' fields give
    the same settings, in the same order, and the same error lines as before."""
    before = json.loads((BEFORE / "settings.json").read_text())
    now = settings_record(ROOT)
    assert list(now["defaults"]) == list(Settings.model_fields)
    assert _without_added(now) == before
    assert len(now["errors"]["bad-experiment.yaml"]) == 5


@pytest.mark.parametrize("record", ["run-q", "run-ucb"])
def test_records_written_before_replay_identically(run, tmp_path, record):
    """A Q-learning run with ``--alpha``/``--epsilon`` (its own kernel) and a discounted-UCB
    run from an experiment file (the general kernel, a learner's own fields), recorded before:
    ``pwdsim rerun`` reads their settings and reproduces every number."""
    out = tmp_path / record
    shutil.copytree(BEFORE / record, out)
    result = run("rerun", out, "--quiet")
    assert result.exit_code == 0, result.output
    assert "identical: all" in result.stdout


def test_settings_hold_each_learners_fields_as_its_model_defines_them():
    """``Settings`` is its own fields and the union of the registered learners' models: each
    learner field with its model's type, constraints, default and description; and a
    learner's model read from settings (``Args.of``) holds the settings' values."""
    own = set(settings_module._Dialogue.model_fields) | {
        n for n in Settings.model_fields if n in Settings.__annotations__}
    learner_fields = {}
    for model in args_models():
        learner_fields.update(model.model_fields)
    assert set(Settings.model_fields) == own | set(learner_fields)
    assert not own & set(learner_fields)
    for name, info in learner_fields.items():
        mine = Settings.model_fields[name]
        assert (mine.annotation, mine.default, mine.description, mine.metadata) == (
            info.annotation, info.default, info.description, info.metadata), name
    custom = Settings(ucb_c=0.5, ucb_discount=0.9, alpha=0.2)
    for spec in LEARNERS.values():
        model = spec.args_model()
        if model is not None:
            assert model.of(custom).model_dump() == {
                n: getattr(custom, n) for n in model.model_fields}, spec.name
    assert LEARNERS["ucb-discounted"].args_model().of(custom).ucb_c == 0.5


def test_a_setting_defined_by_two_learners_or_already_a_setting_is_refused(monkeypatch):
    """Two unrelated models defining one name would make one setting mean two things: refused
    when ``Settings`` is built; a model extending another shares its fields."""

    class Mine(Args):
        ucb_c: float = Field(default=1.0)

    class Extends(Mine):
        mine_more: float = 1.0

    class Agent(Args):
        agent: str = "x"

    ucb1 = LEARNERS["ucb1"].args_model()
    monkeypatch.setattr(settings_module, "args_models", lambda: [Mine, Extends])
    assert list(settings_module._learner_fields()) == ["ucb_c", "mine_more"]
    monkeypatch.setattr(settings_module, "args_models", lambda: [ucb1, Mine])
    with pytest.raises(TypeError, match="'ucb_c' is defined by both UCB1Args and Mine"):
        settings_module._learner_fields()
    monkeypatch.setattr(settings_module, "args_models", lambda: [Agent])
    with pytest.raises(TypeError, match="'agent' is already a setting"):
        settings_module._learner_fields()


def test_a_one_step_learner_on_sessions_is_told_the_registrys_session_learners():
    """The refusal lists exactly the learners registered for sessions, in registry order."""
    settings = Settings(agent="thompson", seeds=1, epochs=1, episodes_per_epoch=1)
    session, _ = session_model(pwdsim.load_profile("moderate-sessions"), settings)
    with pytest.raises(SettingsError) as caught:
        make_job(session, settings)
    listed = str(caught.value).split("Use ")[1].split(" (docs/")[0]
    assert listed.replace(" or ", ", ").split(", ") == list(names_for("sessions"))
    assert "ucb-discounted" in listed and "thompson" not in listed


def test_the_kernel_is_the_registrys_choice(monkeypatch):
    """Q-learning runs in its own kernel because its registry entry says so: registered with
    the general kernel it runs there (the same numbers, bit for bit), and never reaches
    Q-learning's batch."""
    settings = Settings(seeds=3, epochs=2, episodes_per_epoch=20)
    job = make_job(compile_model(pwdsim.load_profile("moderate"), "high", settings), settings)
    calls = []
    batch = replicas._q_learning_batch
    monkeypatch.setattr(replicas, "_q_learning_batch", lambda *a: (calls.append(1), batch(*a)))
    fast = replicas.run_replicas(job, 0, 3)
    assert calls == [1]
    monkeypatch.setitem(LEARNERS, "q-learning",
                        dataclasses.replace(LEARNERS["q-learning"], kernel="general"))
    general = replicas.run_replicas(job, 0, 3)
    assert calls == [1]
    for m in replicas.KERNEL_METRICS:
        assert fast.curves[m].tolist() == general.curves[m].tolist(), m
    assert fast.greedy.tolist() == general.greedy.tolist()
    assert fast.final_v.tolist() == general.final_v.tolist()
