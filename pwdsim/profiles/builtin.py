"""Where the built-in profiles and experiment files are, installed or in a source checkout.

They live once, in ``users/`` and ``experiments/`` at the top of the source tree; the wheel
copies them into the package (see pyproject.toml), so both places are looked in.
"""

from __future__ import annotations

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


def _exists(path: Path) -> bool:
    """``path.exists()``, but False for a path the system refuses to look up (a name over 255
    bytes, a NUL byte), which Python 3.11 raises for; reading it then reports the reason."""
    try:
        return path.exists()
    except (OSError, ValueError):
        return False
