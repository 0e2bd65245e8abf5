"""Reading one file of a results folder, with the errors every reader of such folders gives."""

from __future__ import annotations

from pathlib import Path

from pwdsim.errors import ResultsError

#: The record of a results folder (a run's or a sweep's), written last.
RECORD_FILE = "run.json"


def folder_text(folder: Path | str, name: str, *, give: str, not_one: str) -> str:
    """The UTF-8 text of ``folder/name``, once a write of the folder killed midway is undone
    (``pwdsim.results.atomic.recover``). ``ResultsError`` when the folder is missing ("no
    such folder; give ``give``"), when the file is ("no such file; ``not_one``"), or when it
    cannot be read."""
    from pwdsim.results.atomic import recover

    path = Path(folder) / name
    if not Path(folder).is_dir():
        raise ResultsError(f"{folder}: no such folder; give {give}")
    recover(Path(folder), RECORD_FILE)  # a swap killed midway: the old record back, as SQLite would
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file; {not_one}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
