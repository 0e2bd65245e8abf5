"""A results folder (``pwdsim train/table/plot --out DIR``): its files, checked and written.

- ``metrics.csv`` and ``policy.csv`` (``pwdsim.results.tables``);
- ``summary.json``: what the command's ``--json`` prints;
- any extra files (a figure);
- ``run.json``: the record that replays the run anywhere (``pwdsim.results.record``), written
  last, with the hash of every other file.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from pwdsim.results.atomic import check_folder, write_folder
from pwdsim.results.record import RECORD_FILE, run_record
from pwdsim.results.tables import METRICS_FILE, POLICY_FILE, metrics_csv, policy_csv

SUMMARY_FILE = "summary.json"


def result_files(run: Any, summary: Any, extra: dict[str, bytes] | None = None) -> dict[str, bytes]:
    """Every file of the run's results folder, name -> bytes: ``metrics.csv``,
    ``policy.csv``, ``summary.json`` (``summary``, the command's ``--json`` document),
    ``extra`` files (a figure), and ``run.json``, which lists the others' hashes."""
    files = {
        METRICS_FILE: metrics_csv(run).encode("utf-8"),
        POLICY_FILE: policy_csv(run).encode("utf-8"),
        SUMMARY_FILE: (json.dumps(summary, indent=2, allow_nan=False) + "\n").encode("utf-8"),
        **(extra or {}),
    }
    record = run_record(run, {name: hashlib.sha256(data).hexdigest() for name, data in files.items()})
    files[RECORD_FILE] = (json.dumps(record, indent=2, allow_nan=False) + "\n").encode("utf-8")
    return files


def check_results_folder(folder: Path, *, force: bool = False) -> None:
    """Refuse, before a run, a folder that holds files (unless ``force``): ``ResultsError``."""
    check_folder(Path(folder), overwrite=force)


def write_results(folder: Path, files: dict[str, bytes], *, force: bool = False) -> None:
    """Write a results folder safely (``pwdsim.results.atomic.write_folder``): a new folder appears
    complete or not at all; an existing one is replaced only with ``force``, its record last,
    and the files its old record lists go with it (a figure of an earlier ``plot`` must not
    stay beside a record that does not describe it); other files are left alone."""
    write_folder(Path(folder), files, overwrite=force, last=RECORD_FILE,
                 replaces=_recorded_files(Path(folder)))


def _recorded_files(folder: Path) -> tuple[str, ...]:
    """The plain file names the folder's ``run.json`` lists (none if it has no readable one)."""
    try:
        listed = json.loads((folder / RECORD_FILE).read_text(encoding="utf-8")).get("files", {})
    except (OSError, UnicodeDecodeError, ValueError, AttributeError):
        return ()
    if not isinstance(listed, dict):
        return ()
    return tuple(name for name in listed if isinstance(name, str) and name == Path(name).name
                 and name not in ("", ".", "..", RECORD_FILE))
