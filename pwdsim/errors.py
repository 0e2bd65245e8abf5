"""The project's own exceptions. The CLI maps each to an exit status in one place."""


class PwdsimError(Exception):
    """Base class of every error pwdsim reports to a user as a message, not a traceback."""


class ProfileError(PwdsimError):
    """A profile file could not be read or is invalid; ``diagnostics`` says where and why."""

    def __init__(self, diagnostics):
        self.diagnostics = list(diagnostics)
        first = self.diagnostics[0].format() if self.diagnostics else "invalid profile"
        more = len(self.diagnostics) - 1
        super().__init__(first + (f" (and {more} more)" if more > 0 else ""))


class SettingsError(PwdsimError):
    """Experiment settings are invalid: a bad option value, or a bad experiment file."""


class ResultsError(PwdsimError):
    """A results folder or run record cannot be written or read."""
