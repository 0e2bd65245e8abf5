"""Reading one file of a results folder, with the errors every reader of such folders gives."""

from __future__ import annotations

from pathlib import Path

from pwdsim.errors import ResultsError


def folder_text(folder: Path | str, name: str, *, give: str, not_one: str) -> str:
    """The UTF-8 text of ``folder/name``. ``ResultsError`` when the folder is missing ("no
    such folder; give ``give``"), when the file is ("no such file; ``not_one``"), or when it
    cannot be read."""
    path = Path(folder) / name
    if not Path(folder).is_dir():
        raise ResultsError(f"{folder}: no such folder; give {give}")
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such file; {not_one}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ResultsError(f"{path}: cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
