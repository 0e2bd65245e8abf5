"""``run.json``: the record of a run, complete enough to replay it on another machine.

It holds the versions of pwdsim, Python, numpy and numba, the full command line, every
setting, the root seed's entropy and each replica's spawn key, each profile's name, path,
hash and the text itself, the UTC start and end, and the hash of every other file written
with it. ``read_record`` checks a record strictly (a damaged or hand-edited one is a
``ResultsError`` naming the field), ``replay`` runs it again from what it holds alone, and
``rerun`` compares the numbers of ``metrics.csv`` with the replay's, text for text.
"""

from __future__ import annotations

import json
import platform
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError

from pwdsim.errors import ResultsError, SettingsError
from pwdsim.results import (
    METRICS_FILE, METRICS_KEYS, RECORD_FILE, ProfileSource, Run, metrics_csv,
    profile_from_content, run_experiment, text_hash, utc_text,
)

#: What ``run.json`` says it is, and the version of its layout.
RECORD_FORMAT = "pwdsim-run"
RECORD_VERSION = 1

#: Differences ``rerun`` keeps to show; it counts them all.
DIFFERENCES_KEPT = 10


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


def run_record(run: Run, file_hashes: dict[str, str]) -> dict[str, Any]:
    """The ``run.json`` document of ``run``; ``file_hashes``: sha256 of the files beside it."""
    from pwdsim.seeding import replica_sequence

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
            "spawn_keys": [list(replica_sequence(seed, k).spawn_key) for k in range(run.settings.seeds)],
        },
        "profiles": [
            {"spec": s.spec, "name": s.name, "path": s.path, "sha256": s.sha256, "content": s.content}
            for s in run.sources
        ],
        "started": utc_text(run.started),
        "finished": utc_text(run.finished),
        "files": dict(sorted(file_hashes.items())),
    }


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


class RecordedSeed(_Strict):
    """The root seed's entropy and the spawn key of each replica, in replica order."""

    entropy: StrictInt = Field(ge=0, description="The root SeedSequence's entropy.")
    spawn_keys: list[list[StrictInt]] = Field(description="Replica k's spawn key, [k].")


class RunRecord(_Strict):
    """The layout of ``run.json`` (``RECORD_VERSION`` 1)."""

    format: Literal["pwdsim-run"] = Field(description="Always 'pwdsim-run'.")
    format_version: Literal[1] = Field(description="The version of this layout.")
    command: StrictStr = Field(description="The command that ran: train, table or plot.")
    argv: list[StrictStr] = Field(description="The full command line.")
    versions: dict[StrictStr, StrictStr] = Field(description="pwdsim, python, numpy, numba, platform.")
    settings: dict[StrictStr, Any] = Field(description="Every experiment setting.")
    agents: list[StrictStr] = Field(min_length=1, description="The learners trained, in order.")
    engagement: StrictStr = Field(description="The level trained, or 'all'.")
    chunk_size: StrictInt = Field(ge=1, description="Replicas per chunk of the statistics.")
    seed: RecordedSeed
    profiles: list[RecordedProfile] = Field(min_length=1, description="The profiles, in run order.")
    started: StrictStr = Field(description="UTC start, ISO 8601.")
    finished: StrictStr = Field(description="UTC end, ISO 8601.")
    files: dict[StrictStr, StrictStr] = Field(description="sha256 of each file written beside it.")


@dataclass(frozen=True, eq=False)
class Replayable:
    """A checked record: the record, its settings, and its profiles rebuilt from their text."""

    record: RunRecord
    settings: Any
    sources: tuple[ProfileSource, ...]


def read_record(folder: Path) -> Replayable:
    """Read and check ``folder/run.json``. Raises ``ResultsError`` (or ``ProfileError`` for
    a recorded profile's text) naming the file and the field of every problem."""
    from pwdsim.settings_file import settings_from

    path = Path(folder) / RECORD_FILE
    if not Path(folder).is_dir():
        raise ResultsError(f"{folder}: no such folder; give a folder written by "
                           "`pwdsim train --out DIR` (or table, plot)")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file; {folder} is not a results folder written by "
                           "`pwdsim train --out DIR`") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultsError(problems=[f"{path}:{exc.lineno}:{exc.colno}: error: not valid JSON "
                                     f"({exc.msg}); the record is damaged"]) from None
    try:
        record = RunRecord.model_validate(data)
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
    sources = []
    for i, p in enumerate(record.profiles):
        if text_hash(p.content) != p.sha256:
            raise ResultsError(problems=[f"{path}: error: profiles[{i}].content does not match "
                                         "its sha256; the record was edited or damaged"])
        profile = profile_from_content(p.content, f"{path}[profiles.{i}.content]")
        if profile.name != p.name:
            raise ResultsError(problems=[f"{path}: error: profiles[{i}].name is '{p.name[:40]}' "
                                         f"but its content names '{profile.name}'; the record was "
                                         "edited"])
        sources.append(ProfileSource(p.spec, p.path, p.content, p.sha256, profile))
    return Replayable(record, settings, tuple(sources))


def _validation_lines(path: Path, exc: ValidationError) -> list[str]:
    lines = []
    for err in exc.errors(include_input=False, include_url=False):
        where = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in err["loc"]).replace(".[", "[")
        message = "missing" if err["type"] == "missing" else err["msg"]
        lines.append(f"{path}: error: {where or 'the top level'}: {message}")
    return lines


def _check_consistent(path: Path, record: RunRecord, settings: Any) -> None:
    from pwdsim.settings import AGENTS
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
    if record.seed.spawn_keys != [[k] for k in range(settings.seeds)]:
        fail("seed.spawn_keys", f"they must be [0], [1], ..., [{settings.seeds - 1}] for "
             f"settings.seeds {settings.seeds}")


# ---- replaying and comparing -----------------------------------------------------------------


def replay(replayable: Replayable, *, workers: int | None = None,
           progress: Callable[[int, int], None] | None = None) -> Run:
    """Run the recorded experiment again, from the record's settings and profile texts only."""
    record = replayable.record
    return run_experiment(
        replayable.sources, replayable.settings, agents=record.agents,
        engagement=None if record.engagement == "all" else record.engagement,
        command=record.command, argv=record.argv, workers=workers, keep_curves=True,
        progress=progress, chunk_size=record.chunk_size,
    )


@dataclass(frozen=True)
class Difference:
    """One number of ``metrics.csv`` that differs: its line (1-based, the header is line 1),
    the row's key (profile, engagement, agent, replica, epoch), the column, and both texts."""

    line: int
    key: tuple[str, ...]
    column: str
    recorded: str
    replayed: str


@dataclass(frozen=True)
class RerunReport:
    """What ``rerun`` found: ``compared`` numbers, ``n_different`` of them differing (the
    first ``DIFFERENCES_KEPT`` in ``differences``), and ``notes`` on the profiles and
    versions (a profile file that changed or moved since the run)."""

    folder: str
    compared: int
    n_different: int
    differences: list[Difference] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def identical(self) -> bool:
        return self.n_different == 0


def profile_notes(replayable: Replayable) -> list[str]:
    """One line per recorded profile whose file is no longer at its path or now differs."""
    notes = []
    for source in replayable.sources:
        if source.path is None:
            continue
        path = Path(source.path)
        try:
            now = path.read_bytes().decode("utf-8-sig")
        except FileNotFoundError:
            notes.append(f"profile '{source.name}': {path} is no longer there (moved or deleted); "
                         "replaying the content recorded in run.json")
            continue
        except (OSError, ValueError):  # ValueError: undecodable, or a NUL byte in the path
            notes.append(f"profile '{source.name}': {path} cannot be read now; replaying the "
                         "content recorded in run.json")
            continue
        if text_hash(now) != source.sha256:
            notes.append(f"profile '{source.name}': {path} has changed since the run; replaying "
                         "the content recorded in run.json")
    return notes


def version_notes(record: RunRecord) -> list[str]:
    """One line per version that differs from the recorded one."""
    now = versions()
    return [f"{name} was {then} when the run was recorded, now {now.get(name, 'unknown')}"
            for name, then in record.versions.items()
            if name in ("pwdsim", "python", "numpy", "numba") and now.get(name) != then]


def compare_metrics(recorded: str, replayed: str) -> tuple[int, int, list[Difference]]:
    """Compare two ``metrics.csv`` texts: (numbers compared, numbers that differ, the first
    ``DIFFERENCES_KEPT`` differences).

    The numbers compared are the metric cells of every row either text has. A row whose keys
    (profile, engagement, agent, replica, epoch) differ, or that one text lacks, counts all its
    numbers as different, once; otherwise each metric cell is compared as text (the numbers
    are written repr-exact, so equal text is equal bits). A different header makes the columns
    incomparable: every number counts as different."""
    old, new = recorded.splitlines(), replayed.splitlines()
    header = new[0].split(",") if new else []
    n_keys = len(METRICS_KEYS)
    n_numbers = max(len(header) - n_keys, 0)
    n_rows = max(len(old), len(new)) - 1
    compared = max(n_rows, 0) * n_numbers
    if not old or old[0] != (new[0] if new else ""):
        return compared, max(compared, 1), [
            Difference(1, (), "header", old[0] if old else "(empty)", new[0] if new else "")
        ]
    kept: list[Difference] = []
    different = 0
    for i in range(1, n_rows + 1):
        a = old[i].split(",") if i < len(old) else None
        b = new[i].split(",") if i < len(new) else None
        if a == b:
            continue
        if a is None or b is None or a[:n_keys] != b[:n_keys] or len(a) != len(b):
            different += n_numbers
            if len(kept) < DIFFERENCES_KEPT:
                shown = lambda cells: "(missing)" if cells is None else ",".join(cells)  # noqa: E731
                kept.append(Difference(i + 1, tuple((b or a)[:n_keys]), "row", shown(a), shown(b)))
            continue
        for column, x, y in zip(header[n_keys:], a[n_keys:], b[n_keys:]):
            if x != y:
                different += 1
                if len(kept) < DIFFERENCES_KEPT:
                    kept.append(Difference(i + 1, tuple(b[:n_keys]), column, x, y))
    return compared, different, kept


def rerun(folder: Path, *, workers: int | None = None,
          progress: Callable[[int, int], None] | None = None,
          on_note: Callable[[str], None] | None = None) -> RerunReport:
    """Replay the run recorded in ``folder`` and compare every number of its
    ``metrics.csv`` with the replay's. ``on_note(line)`` hears each note (a profile file that
    changed or moved, a version that differs) before the replay starts. Raises
    ``ResultsError`` for a damaged record or a missing ``metrics.csv``."""
    replayable = read_record(folder)
    metrics_path = Path(folder) / METRICS_FILE
    try:
        recorded = metrics_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ResultsError(f"{metrics_path}: no such file; nothing to compare the replay with") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{metrics_path}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
    notes = profile_notes(replayable) + version_notes(replayable.record)
    for note in notes if on_note is not None else ():
        on_note(note)
    replayed = metrics_csv(replay(replayable, workers=workers, progress=progress))
    compared, n_different, differences = compare_metrics(recorded, replayed)
    return RerunReport(str(folder), compared, n_different, differences, notes)
