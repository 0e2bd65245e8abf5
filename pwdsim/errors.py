"""The project's own exceptions. The CLI maps each to an exit status in one place.

Each error knows the lines a user is shown (``lines()``): one problem a line, in the form
``FILE:LINE:COL: error: ...`` where a file is at fault, else ``error: ...``.
"""


class PwdsimError(Exception):
    """Base class of every error pwdsim reports to a user as a message, not a traceback.

    ``problems``, when given, are complete lines (``FILE:LINE:COL: error: ...`` or
    ``error: --option: ...``), one a problem; the message is then their first."""

    def __init__(self, message: str = "", *, problems: list[str] | None = None):
        self.problems = list(problems or [])
        super().__init__(message or (self.problems[0] if self.problems else type(self).__doc__))

    def lines(self) -> list[str]:
        """What a user is shown: one problem a line."""
        return self.problems or [f"error: {self}"]


class ProfileError(PwdsimError):
    """A profile file could not be read or is invalid; ``diagnostics`` says where and why."""

    def __init__(self, diagnostics):
        self.diagnostics = list(diagnostics)
        first = self.diagnostics[0].format() if self.diagnostics else "invalid profile"
        more = len(self.diagnostics) - 1
        super().__init__(first + (f" (and {more} more)" if more > 0 else ""),
                         problems=[d.format() for d in self.diagnostics])


class SettingsError(PwdsimError):
    """Experiment settings are invalid: a bad option value, or a bad experiment file."""


class ResultsError(PwdsimError):
    """A results folder or run record cannot be written or read."""


class AlreadyExists(ResultsError):
    """A file that must be new already exists (and was left untouched)."""


class DependencyError(PwdsimError):
    """An optional dependency a command needs is not installed; the message says how to."""


def install_command(extra: str) -> str:
    """The pip command that installs pwdsim's optional ``extra`` (``"plot"``, ``"gym"``), in a
    form that works here. pwdsim is not on the package index, so ``pip install 'pwdsim[plot]'``
    fails; from a source tree (the package runs from one, or was installed from one) the
    command names it: ``pip install '.[plot]'`` in it, ``pip install '/path/to/it[plot]'``
    elsewhere. Otherwise the extra's own requirements: ``pip install 'matplotlib>=3.8'``."""
    from pathlib import Path

    tree = _source_tree()
    if tree is not None:
        return f"pip install '{'.' if tree == Path.cwd().resolve() else tree}[{extra}]'"
    from importlib import metadata

    try:
        wanted = [r.split(";")[0].strip() for r in metadata.requires("pwdsim") or []
                  if r.replace('"', "'").partition(";")[2].strip() == f"extra == '{extra}'"]
    except metadata.PackageNotFoundError:
        wanted = []
    return "pip install " + (" ".join(f"'{r}'" for r in wanted) or f"'pwdsim[{extra}]'")


def _source_tree():
    """The folder of a pyproject.toml naming pwdsim: beside the package (a clone, an editable
    install), else the local folder pip installed it from (its direct_url.json); or None."""
    import json
    import tomllib
    from importlib import metadata
    from pathlib import Path
    from urllib.parse import unquote, urlparse

    candidates = [Path(__file__).resolve().parent.parent]
    try:
        origin = json.loads(metadata.distribution("pwdsim").read_text("direct_url.json") or "{}")
    except (metadata.PackageNotFoundError, ValueError):
        origin = {}
    url = urlparse(str(origin.get("url", "")))
    if url.scheme == "file" and "dir_info" in origin:
        candidates.append(Path(unquote(url.path)))
    for root in candidates:
        try:
            with open(root / "pyproject.toml", "rb") as file:
                if tomllib.load(file).get("project", {}).get("name") == "pwdsim":
                    return root.resolve()
        except (OSError, tomllib.TOMLDecodeError):
            continue
    return None


class PolicyError(PwdsimError):
    """A policy file cannot be read or is invalid, or a robot session was driven wrongly."""
