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


class DependencyError(PwdsimError):
    """An optional dependency a command needs is not installed; the message says how to."""
