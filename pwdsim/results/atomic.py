"""Safe writes: a file is either its old self or completely new, never half-written."""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from pwdsim.errors import AlreadyExists, ResultsError
from pwdsim.sim.engine.interrupts import deferred


#: One lock per file rewritten in place (its resolved path), for the threads of this process.
_LOCKS: dict[str, threading.Lock] = {}
_LOCKS_GUARD = threading.Lock()


@contextlib.contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold the lock of ``path`` for a check-then-write (``with locked(path): ...``): a lock
    per file for this process's threads, and an advisory lock (``flock``) on its folder for
    other processes that take it too (two ``pwdsim serve`` of the same folder). The folder,
    not the file: a file replaced by a rename is a new file, which a lock on the old one would
    not cover, and a lock file beside it would be litter. Editors take no such lock; what they
    write between a check and the rename is caught by reading the file back."""
    path = Path(path).absolute()
    with _LOCKS_GUARD:
        lock = _LOCKS.setdefault(str(path), threading.Lock())
    with lock:
        handle = _lock_folder(path.parent)
        try:
            yield
        finally:
            if handle is not None:
                os.close(handle)  # closing the descriptor releases its flock


def _lock_folder(folder: Path) -> int | None:
    """A descriptor of ``folder`` holding an exclusive ``flock``, or None where there is none
    (not POSIX, or a file system that refuses it: the in-process lock still holds)."""
    try:
        import fcntl
    except ImportError:
        return None
    try:
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
    except OSError:
        os.close(handle)
        return None
    return handle


def write_atomic(path: Path, data: str | bytes, *, overwrite: bool = False) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, flushed to disk
    and renamed over the target. Without ``overwrite`` an existing file is refused
    (``ResultsError``) and left untouched; so is the target if anything fails midway."""
    path = Path(path)
    if path.exists() and not overwrite:
        raise _exists(path)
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
        if overwrite:
            os.replace(temporary, path)
        else:
            _link_new(Path(temporary), path)
    except BaseException as exc:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(exc, FileExistsError):
            raise _exists(path) from None
        if isinstance(exc, OSError):
            raise ResultsError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise


def _exists(path: Path) -> AlreadyExists:
    return AlreadyExists(f"{path} already exists; choose another name, or pass --force to "
                         "replace it")


def _link_new(temporary: Path, path: Path) -> None:
    """Put ``temporary`` at ``path`` only if nothing is there: a hard link fails with
    ``FileExistsError`` when ``path`` exists, in one step, so that two writers of the same new
    file cannot both succeed (a check then a rename can). Where the file system has no hard
    links, the check and the rename."""
    try:
        os.link(temporary, path)
    except FileExistsError:
        raise
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV,
                             errno.EMLINK):
            raise
        if path.exists():
            raise FileExistsError(str(path)) from None
        os.replace(temporary, path)
        return
    temporary.unlink(missing_ok=True)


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
                 last: str | None = None, replaces: tuple[str, ...] = ()) -> None:
    """Write ``files`` (name -> content) into ``folder``, all or nothing as far as a file
    system allows.

    A new folder is filled under a temporary name beside it and renamed into place, so it
    appears complete or not at all. An existing one (only with ``overwrite``) gets every file
    written to a temporary name inside it first; only when all are on disk are they swapped
    in (``_swap``): a failed or interrupted swap puts the old files back, and even a crash
    midway leaves the old record (``last``, the run record) beside the old files, the new one
    beside the new files, or no record at all, never a record beside files it does not
    describe, and never a half-written file. ``replaces``: names of old files to remove in
    the same swap (the old run's files that the new one does not write); files of the folder
    in neither are left alone.
    """
    folder = Path(folder)
    check_folder(folder, overwrite=overwrite)
    order = sorted(files, key=lambda name: name == last)
    parent = folder.parent if str(folder.parent) else Path(".")
    _remove_staging(parent, folder.name)  # a killed run's, of this folder
    if last is not None and folder.is_dir():
        recover(folder, last, temporaries=True)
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
        with deferred(), locked(folder / (last or ".swap")):  # a Ctrl-C waits for the swap
            # (a few renames) or its undoing; a reader's recover() waits for it too
            _swap(staged, folder / last if last is not None else None,
                  [folder / name for name in replaces if name not in files])
    except BaseException as exc:
        for temporary, _ in staged:
            temporary.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise ResultsError(f"cannot write in {folder}: {exc.strerror or exc}") from None
        raise
    _sync_folder(folder)


#: The name of a temporary file of ``write_atomic`` or ``_stage`` (``.NAME.XXXXXXXX.tmp``) or
#: of an old file moved aside by ``_swap`` (``.NAME.XXXXXXXX.old``): mkstemp's 8 characters.
_LEFTOVER = re.compile(r"\.(?P<name>.+)\.[a-z0-9_]{8}\.(?P<kind>tmp|old)")


def recover(folder: Path, record: str, *, temporaries: bool = False) -> None:
    """Put ``folder`` back in a state its record describes after a writer was killed, as
    SQLite rolls back a hot journal when a database is next opened. A swap (``_swap``) moves
    the old record aside first and puts the new one in place last; so a folder without its
    ``record`` but with files moved aside (``.NAME.XXXXXXXX.old``) was killed mid-swap: each
    is renamed back over what replaced it, the old record last, and the folder is the old run
    again. With its record, the swap had finished: the files moved aside are deleted.
    ``temporaries``: also delete the killed writers' temporary files (``.NAME.XXXXXXXX.tmp``)
    (only a writer asks: a reader must not take a live writer's file away). Under the
    folder's lock (``locked``), so never in the middle of a live swap. Nothing is raised: what
    cannot be done is left for the next open."""
    folder = Path(folder)
    try:
        with locked(folder / record):
            entries = [(e, _LEFTOVER.fullmatch(e.name)) for e in folder.iterdir()]
            leftovers = [(e, m) for e, m in entries if m is not None and e.is_file()]
            asides = [(e, m["name"]) for e, m in leftovers if m["kind"] == "old"]
            if asides and not (folder / record).exists():
                for path, name in sorted(asides, key=lambda a: a[1] == record):
                    with contextlib.suppress(OSError):
                        os.replace(path, folder / name)
            else:
                for path, _ in asides:
                    with contextlib.suppress(OSError):
                        path.unlink()
            if temporaries:
                for path, match in leftovers:
                    if match["kind"] == "tmp":
                        with contextlib.suppress(OSError):
                            path.unlink()
    except OSError:
        return


def _remove_staging(parent: Path, name: str) -> None:
    """Delete the staging folders (``.NAME.XXXXXXXX.tmp``) a killed ``write_folder`` of
    ``parent/name`` left: the run that made one is gone, and the next run of the folder
    replaces it."""
    try:
        found = [e for e in parent.iterdir() if e.is_dir() and (m := _LEFTOVER.fullmatch(e.name))
                 and m["kind"] == "tmp" and m["name"] == name]
    except OSError:
        return
    for staging in found:
        _remove_tree(staging)


def _swap(staged: list[tuple[Path, Path]], record: Path | None, removed: list[Path]) -> None:
    """Rename each staged ``(temporary, target)`` over its target, each old file (and each of
    ``removed``) kept under a temporary name until all are in place, then deleted. If a rename
    fails, every old file is put back (the old record last, and only if all the others are)
    and the error re-raised. The old ``record`` is moved aside first and the new one (last of
    ``staged``) put in place last, so that between the two the folder holds no record."""
    kept: list[tuple[Path, Path | None]] = []  # (target, where its old file is, or None)
    try:
        if record is not None and record.exists():
            kept.append((record, _aside(record)))
        for target in removed:
            if target.is_file():
                kept.append((target, _aside(target)))
        for temporary, target in staged:
            if not (kept and target == kept[0][0]):  # not the record already moved aside
                kept.append((target, _aside(target) if target.exists() else None))
            os.replace(temporary, target)
    except BaseException:
        restored = True
        for target, old in reversed(kept):
            if target == record and not restored:
                break  # a file could not be put back: no record claims the folder
            try:
                if old is None:
                    target.unlink(missing_ok=True)
                else:
                    os.replace(old, target)
            except OSError:
                restored = False
        raise
    for _, old in kept:
        if old is not None:
            with contextlib.suppress(OSError):
                old.unlink()


def _aside(path: Path) -> Path:
    """Move ``path`` to a new name beside it (``.NAME.XXXXXXXX.old``), in one rename, and
    return that name. No placeholder is made first (as ``mkstemp`` would): a writer killed
    here leaves the file moved or not, never an empty file that ``recover`` could take for
    the old one."""
    import secrets

    while True:
        name = path.parent / f".{path.name}.{secrets.token_hex(4)}.old"
        if not os.path.lexists(name):
            break
    os.replace(path, name)
    return name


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
