"""``run.json``: the record of a run, complete enough to replay it on another machine.

It holds the versions of pwdsim, Python, numpy and numba, the full command line, every
setting, the root seed's entropy and the rule giving each replica's spawn key, each
profile's name, path, hash and the text itself, the UTC start and end, and the hash of every
other file written with it. ``read_record`` checks a record strictly (a damaged or
hand-edited one is a ``ResultsError`` naming the field); ``pwdsim.results.rerun`` replays it.

Version 1 of the layout listed every replica's spawn key (about 1 MB at 100,000 replicas);
version 2 writes the rule instead, ``SPAWN_KEY_RULE``. Both are read.
"""

from __future__ import annotations

import json
import platform
from dataclasses import dataclass
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError

from pwdsim.errors import ResultsError, SettingsError
from pwdsim.results.reading import RECORD_FILE  # the record's file in a results folder
from pwdsim.sim.run import ProfileSource, Run, profile_from_content, text_hash

#: What ``run.json`` says it is, and the version of its layout written.
RECORD_FORMAT = "pwdsim-run"
RECORD_VERSION = 3

#: How replica k's generator is seeded, as version 2 records it:
#: ``SeedSequence(entropy, spawn_key=(k,))`` for k = 0 .. replicas - 1 (``pwdsim.sim.engine.seeding``).
SPAWN_KEY_RULE = "replica k: [k]"


def versions() -> dict[str, str]:
    """The versions a run depends on: pwdsim, Python, numpy, numba, and the platform."""
    from pwdsim import __version__

    def of(package: str) -> str:
        try:
            return metadata.version(package)
        except metadata.PackageNotFoundError:
            return "not installed"

    return {"pwdsim": __version__, "python": platform.python_version(), "numpy": of("numpy"),
            "numba": of("numba"), "platform": platform.platform()}


def utc_text(moment: datetime) -> str:
    """``2025-01-31T12:00:00.123Z``."""
    return moment.astimezone(timezone.utc).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def run_record(run: Run, file_hashes: dict[str, str]) -> dict[str, Any]:
    """The ``run.json`` document of ``run``; ``file_hashes``: sha256 of the files beside it."""
    from pwdsim.sim.engine.seeding import replica_sequence

    seed = run.settings.seed
    return {
        "format": RECORD_FORMAT,
        "format_version": RECORD_VERSION,
        "command": run.command,
        "argv": list(run.argv),
        "versions": versions(),
        "settings": run.settings.model_dump(mode="json"),
        "agents": list(run.agents),
        "engagement": run.engagement or "all",
        "chunk_size": run.chunk_size,
        "seed": {
            "entropy": int(replica_sequence(seed, 0).entropy),
            "replicas": int(run.settings.seeds),
            "spawn_keys": SPAWN_KEY_RULE,
        },
        "profiles": [_recorded(s) for s in run.sources],
        "started": utc_text(run.started),
        "finished": utc_text(run.finished),
        "files": dict(sorted(file_hashes.items())),
    }


def _recorded(source: ProfileSource) -> dict[str, Any]:
    """One profile's entry: what was given, where it was, its text and hash; and, for a
    profile that declines, the same of its target (version 3)."""
    entry: dict[str, Any] = {"spec": source.spec, "name": source.name, "path": source.path,
                             "sha256": source.sha256, "content": source.content}
    if source.target is not None:
        entry["target"] = _recorded(source.target)
    return entry


# ---- reading a record ------------------------------------------------------------------------


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RecordedProfile(_Strict):
    """One profile as recorded: what the user gave, where it was, its text and its hash."""

    spec: StrictStr = Field(description="The profile argument as given: a path or a built-in name.")
    name: StrictStr = Field(description="The profile's name.")
    path: StrictStr | None = Field(description="The file it was read from, absolute; null if made in Python.")
    sha256: StrictStr = Field(pattern=r"^[0-9a-f]{64}$", description="sha256 of content in UTF-8, hex.")
    content: StrictStr = Field(description="The profile's YAML text.")
    target: RecordedProfile | None = Field(
        default=None, description="Version 3: the profile a declining one declines toward "
        "(`dynamics.progression.toward`), recorded the same way; absent otherwise.")


class RecordedSeed(_Strict):
    """The root seed's entropy, the number of replicas and the rule of their spawn keys."""

    entropy: StrictInt = Field(ge=0, description="The root SeedSequence's entropy.")
    replicas: StrictInt = Field(ge=1, description="How many replicas: settings.seeds.")
    spawn_keys: Literal["replica k: [k]"] = Field(description="The rule: replica k's spawn key "
                                                  "is [k], for k = 0 .. replicas - 1.")


class RecordedSeedKeys(_Strict):
    """Version 1: the root seed's entropy and the spawn key of each replica, listed in order."""

    entropy: StrictInt = Field(ge=0, description="The root SeedSequence's entropy.")
    spawn_keys: list[list[StrictInt]] = Field(description="Replica k's spawn key, [k].")


class RunRecord(_Strict):
    """The fields of ``run.json`` that every version of its layout has."""

    format: Literal["pwdsim-run"] = Field(description="Always 'pwdsim-run'.")
    command: StrictStr = Field(description="The command that ran: train, table or plot.")
    argv: list[StrictStr] = Field(description="The full command line.")
    versions: dict[StrictStr, StrictStr] = Field(description="pwdsim, python, numpy, numba, platform.")
    settings: dict[StrictStr, Any] = Field(description="Every experiment setting.")
    agents: list[StrictStr] = Field(min_length=1, description="The learners trained, in order.")
    engagement: StrictStr = Field(description="The level trained, or 'all'.")
    chunk_size: StrictInt = Field(ge=1, description="Replicas per chunk of the statistics.")
    profiles: list[RecordedProfile] = Field(min_length=1, description="The profiles, in run order.")
    started: StrictStr = Field(description="UTC start, ISO 8601.")
    finished: StrictStr = Field(description="UTC end, ISO 8601.")
    files: dict[StrictStr, StrictStr] = Field(description="sha256 of each file written beside it.")


class RunRecordV3(RunRecord):
    """The layout of ``run.json``, ``RECORD_VERSION`` 3: the spawn keys as a rule, and a
    declining profile's target recorded with it."""

    format_version: Literal[3] = Field(description="The version of this layout.")
    seed: RecordedSeed


class RunRecordV2(RunRecord):
    """Version 2, read but no longer written: as 3, without recorded targets (a declining
    profile's target was read again from its file)."""

    format_version: Literal[2] = Field(description="The version of this layout.")
    seed: RecordedSeed


class RunRecordV1(RunRecord):
    """Version 1, read but no longer written: every replica's spawn key listed."""

    format_version: Literal[1] = Field(description="The version of this layout.")
    seed: RecordedSeedKeys


#: The layouts read, by ``format_version``.
LAYOUTS: dict[int, type[RunRecord]] = {1: RunRecordV1, 2: RunRecordV2, 3: RunRecordV3}


@dataclass(frozen=True, eq=False)
class Replayable:
    """A checked record: the record, its settings, and its profiles rebuilt from their text."""

    record: RunRecord
    settings: Any
    sources: tuple[ProfileSource, ...]


def read_record(folder: Path) -> Replayable:
    """Read and check ``folder/run.json``. Raises ``ResultsError`` (or ``ProfileError`` for
    a recorded profile's text) naming the file and the field of every problem."""
    from pwdsim.sim.settings_file import settings_from

    from pwdsim.results.reading import folder_text

    path = Path(folder) / RECORD_FILE
    text = folder_text(folder, RECORD_FILE,
                       give="a folder written by `pwdsim train --out DIR` (or table, plot)",
                       not_one=f"{folder} is not a results folder written by "
                       "`pwdsim train --out DIR`")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultsError(problems=[f"{path}:{exc.lineno}:{exc.colno}: error: not valid JSON "
                                     f"({exc.msg}); the record is damaged"]) from None
    version = data.get("format_version") if isinstance(data, dict) else None
    layout = LAYOUTS.get(version) if type(version) is int else None
    if isinstance(data, dict) and "format_version" in data and layout is None:
        raise ResultsError(problems=[f"{path}: error: format_version: {str(version)[:40]} is not "
                                     f"one this pwdsim reads ({' or '.join(map(str, LAYOUTS))}); "
                                     "the record was edited, or written by a newer pwdsim"])
    try:
        record = (layout or RunRecordV3).model_validate(data)
    except ValidationError as exc:
        raise ResultsError(problems=_validation_lines(path, exc)) from None
    try:
        settings = settings_from(record.settings)
    except SettingsError as exc:  # lines of "error: --some-field: message"
        lines = []
        for line in exc.lines():
            option, _, message = line.removeprefix("error: --").partition(": ")
            lines.append(f"{path}: error: settings.{option.replace('-', '_')}: {message}")
        raise ResultsError(problems=lines) from None
    _check_consistent(path, record, settings)
    sources = tuple(_replayed(path, (f"profiles[{i}]", f"profiles.{i}"), p)
                    for i, p in enumerate(record.profiles))
    return Replayable(record, settings, sources)


def _replayed(path: Path, where: tuple[str, str], p: RecordedProfile) -> ProfileSource:
    """The source of one recorded profile, rebuilt from its text (its target's too, and used
    in place of any file), after checking both against their hashes and names. ``where``: the
    entry as a message names it (``profiles[0]``) and as a file name for the text's lines
    (``profiles.0``)."""
    field, display = where
    if text_hash(p.content) != p.sha256:
        raise ResultsError(problems=[f"{path}: error: {field}.content does not match its sha256; "
                                     "the record was edited or damaged"])
    target = None if p.target is None else _replayed(
        path, (f"{field}.target", f"{display}.target"), p.target)
    profile = profile_from_content(p.content, f"{path}[{display}.content]",
                                   target=target and target.profile)
    if profile.name != p.name:
        raise ResultsError(problems=[f"{path}: error: {field}.name is '{p.name[:40]}' but its "
                                     f"content names '{profile.name}'; the record was edited"])
    return ProfileSource(p.spec, p.path, p.content, p.sha256, profile, target)


def _validation_lines(path: Path, exc: ValidationError) -> list[str]:
    lines = []
    for err in exc.errors(include_input=False, include_url=False):
        where = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in err["loc"]).replace(".[", "[")
        message = "missing" if err["type"] == "missing" else err["msg"]
        lines.append(f"{path}: error: {where or 'the top level'}: {message}")
    return lines


def _check_consistent(path: Path, record: RunRecord, settings: Any) -> None:
    from pwdsim.sim.settings import AGENTS
    from pwdsim.vocab import ENGAGEMENT_LEVELS

    def fail(where: str, message: str) -> None:
        raise ResultsError(problems=[f"{path}: error: {where}: {message}; the record was edited "
                                     "or damaged"])

    for i, agent in enumerate(record.agents):
        if agent not in AGENTS:
            fail(f"agents[{i}]", f"'{agent[:40]}' is not a learner ({', '.join(AGENTS)})")
    if record.agents[0] != settings.agent:
        fail("agents[0]", f"'{record.agents[0]}' is not settings.agent '{settings.agent}'")
    if record.engagement != "all" and record.engagement not in ENGAGEMENT_LEVELS:
        fail("engagement", f"'{record.engagement[:40]}' is not 'all' nor one of "
             f"{', '.join(ENGAGEMENT_LEVELS)}")
    if record.seed.entropy != settings.seed:
        fail("seed.entropy", f"{record.seed.entropy} is not settings.seed {settings.seed}")
    if isinstance(record.seed, RecordedSeed) and record.seed.replicas != settings.seeds:
        fail("seed.replicas", f"{record.seed.replicas} is not settings.seeds {settings.seeds}")
    if isinstance(record.seed, RecordedSeedKeys) and (
            record.seed.spawn_keys != [[k] for k in range(settings.seeds)]):
        fail("seed.spawn_keys", f"they must be [0], [1], ..., [{settings.seeds - 1}] for "
             f"settings.seeds {settings.seeds}")
