"""Safe writes: a file is either its old self or completely new, never half-written."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from pwdsim.errors import ResultsError


def write_atomic(path: Path, data: str | bytes, *, overwrite: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, flushed to disk
    and renamed over the target. Without ``overwrite`` an existing file is refused
    (``ResultsError``) and left untouched; so is the target if anything fails midway."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise ResultsError(f"{path} already exists; choose another name, or pass --force to replace it")
    folder = path.parent if str(path.parent) else Path(".")
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise ResultsError(f"cannot write in {folder}: {exc.strerror or exc}") from None
    try:
        os.chmod(temporary, 0o666 & ~_umask())  # as an ordinary new file, not mkstemp's 0600
        with os.fdopen(handle, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(temporary, path)
    except BaseException as exc:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise ResultsError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise


def check_folder(folder: Path, *, overwrite: bool = False) -> None:
    """Refuse (``ResultsError``) a results folder that already holds files, unless
    ``overwrite``; refuse a path that is a file. Called before a long run, so that it is not
    wasted, and again by ``write_folder``."""
    folder = Path(folder)
    try:
        if folder.exists() and not folder.is_dir():
            raise ResultsError(f"{folder} is a file, not a folder; give a folder name for the results")
        above = next((p for p in folder.absolute().parents if p.exists()), None)
    except (OSError, ValueError) as exc:
        raise ResultsError(f"{folder} is not a usable folder name: "
                           f"{getattr(exc, 'strerror', None) or exc}") from None
    if above is not None and not above.is_dir():
        raise ResultsError(f"{folder} cannot be made: {above} is a file, not a folder")
    if folder.is_dir() and not overwrite:
        held = sorted(p.name for p in folder.iterdir())
        if held:
            shown = ", ".join(held[:4]) + (", ..." if len(held) > 4 else "")
            raise ResultsError(f"{folder} already holds files ({shown}); choose another folder, "
                               "or pass --force to replace them")


def write_folder(folder: Path, files: dict[str, str | bytes], *, overwrite: bool = False,
                 last: str | None = None) -> None:
    """Write ``files`` (name -> content) into ``folder``, all or nothing as far as a file
    system allows.

    A new folder is filled under a temporary name beside it and renamed into place, so it
    appears complete or not at all. An existing one (only with ``overwrite``) gets every file
    written to a temporary name inside it first; only when all are on disk are they renamed
    over the old ones, ``last`` (the run record) removed first and renamed last, so that an
    interruption leaves the old files, or new ones without a record claiming them, never a
    half-written file. Files of the folder not in ``files`` are left alone.
    """
    folder = Path(folder)
    check_folder(folder, overwrite=overwrite)
    order = sorted(files, key=lambda name: name == last)
    parent = folder.parent if str(folder.parent) else Path(".")
    if not folder.exists():
        try:
            parent.mkdir(parents=True, exist_ok=True)
            staging = Path(tempfile.mkdtemp(dir=parent, prefix=f".{folder.name}.", suffix=".tmp"))
            os.chmod(staging, 0o777 & ~_umask())
        except OSError as exc:
            raise ResultsError(f"cannot create {folder}: {exc.strerror or exc}") from None
        try:
            for name in order:
                os.replace(_stage(staging / name, files[name]), staging / name)
            os.rename(staging, folder)
        except BaseException as exc:
            _remove_tree(staging)
            if isinstance(exc, OSError):
                raise ResultsError(f"cannot create {folder}: {exc.strerror or exc}") from None
            raise
        _sync_folder(parent)
        return
    staged: list[tuple[Path, Path]] = []
    try:
        for name in order:
            staged.append((_stage(folder / name, files[name]), folder / name))
        if last is not None:
            (folder / last).unlink(missing_ok=True)
        for temporary, target in staged:
            os.replace(temporary, target)
    except BaseException as exc:
        for temporary, _ in staged:
            temporary.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise ResultsError(f"cannot write in {folder}: {exc.strerror or exc}") from None
        raise
    _sync_folder(folder)


def _stage(path: Path, data: str | bytes) -> Path:
    """``data`` written and flushed to disk under a temporary name beside ``path``."""
    mode = "wb" if isinstance(data, bytes) else "w"
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(temporary, 0o666 & ~_umask())  # as an ordinary new file, not mkstemp's 0600
        with os.fdopen(handle, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return Path(temporary)


def _umask() -> int:
    """The process's file-creation mask (read by setting it, then restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _remove_tree(folder: Path) -> None:
    import shutil

    shutil.rmtree(folder, ignore_errors=True)


def _sync_folder(folder: Path) -> None:
    """Flush a folder's entries (the renames) to disk where the OS allows it."""
    try:
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)
