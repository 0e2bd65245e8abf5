"""Where the built-in profiles and experiment files are, installed or in a source checkout.

They live once, in ``users/`` and ``experiments/`` at the top of the source tree; the wheel
copies them into the package (see pyproject.toml), so both places are looked in.
"""

from __future__ import annotations

import difflib
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent.parent  # the pwdsim package


def data_dir(kind: str) -> Path:
    """The folder of built-in ``users`` or ``experiments``."""
    installed = _PACKAGE / kind
    return installed if installed.is_dir() else _PACKAGE.parent / kind


def builtin_profiles() -> dict[str, Path]:
    """Built-in profile names -> their files, in cognition order where names are cognitions."""
    from pwdsim.vocab import COGNITION_LEVELS

    found = {p.stem: p for p in sorted(data_dir("users").glob("*.yaml"))}
    order = {name: i for i, name in enumerate(COGNITION_LEVELS)}
    return dict(sorted(found.items(), key=lambda kv: (order.get(kv[0], len(order)), kv[0])))


def session_profiles() -> dict[str, Path]:
    """Built-in profiles with sessions (``users/sessions/``): names -> files. They are built-in
    names too, but not part of the paper's cohort (``--all`` means the paper's four users)."""
    return {p.stem: p for p in sorted((data_dir("users") / "sessions").glob("*.yaml"))}


def resolve_profile(spec: str | Path) -> Path:
    """The file a command-line profile argument means: an existing path, else a built-in name.

    A name that is neither is returned as a path, so that reading it reports "no such file".
    """
    path = Path(spec)
    if path.suffix in (".yaml", ".yml") or len(path.parts) > 1 or _exists(path):
        return path
    return {**builtin_profiles(), **session_profiles()}.get(str(spec), path)


def missing_profile(path: Path) -> str:
    """What a profile argument naming no file is told: the file it probably meant (``mrs-k``
    for the ``mrs-k.yaml`` beside it, ``users/mrs-k.yaml``, a near spelling), else the
    built-in names; the closest built-in name either way, when one is close."""
    from pwdsim.profiles.diagnostics import did_you_mean

    names = list(builtin_profiles())
    close = difflib.get_close_matches(path.name.lower(), names, n=1, cutoff=0.6)
    nearby = _nearby_file(path)
    if nearby is not None:
        builtin = f", or the built-in profile '{close[0]}'" if close else ""
        return f"no such file; did you mean {nearby}{builtin}?"
    return (f"no such file; check the path, or give a built-in profile name: {', '.join(names)}"
            f"{did_you_mean(path.name, names)}")


def _nearby_file(path: Path) -> Path | None:
    """A profile file beside ``path`` (or in ``users/``, for a bare name) with its name, or
    one spelt nearly like it; None if there is none."""
    stem = (path.stem if path.suffix in (".yaml", ".yml") else path.name).lower()
    folders = [path.parent, *([Path("users")] if len(path.parts) == 1 else [])]
    files: list[Path] = []
    for folder in folders:
        try:
            files += sorted(f for f in folder.iterdir() if f.suffix in (".yaml", ".yml"))
        except OSError:  # no such folder, or not one we may read
            continue
    stems = [f.stem.lower() for f in files]
    match = stem if stem in stems else next(
        iter(difflib.get_close_matches(stem, stems, n=1, cutoff=0.8)), None)
    return files[stems.index(match)] if match is not None else None


def _exists(path: Path) -> bool:
    """``path.exists()``, but False for a path the system refuses to look up (a name over 255
    bytes, a NUL byte), which Python 3.11 raises for; reading it then reports the reason."""
    try:
        return path.exists()
    except (OSError, ValueError):
        return False
