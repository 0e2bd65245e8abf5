"""pwdsim: simulated dialogues between a social robot and people living with dementia.

The Python API in brief (the CLI is a thin layer over it)::

    import pwdsim
    profile = pwdsim.load_profile("moderate")          # a built-in name or a path
    reports = pwdsim.check_paths(["users/"])           # every diagnostic, with lines
    settings = pwdsim.Settings(epochs=50)              # the paper's defaults, overridable

Names are imported on first use, so that ``import pwdsim`` stays fast.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "load_profile": "pwdsim.check",
    "check_file": "pwdsim.check",
    "check_paths": "pwdsim.check",
    "Report": "pwdsim.check",
    "Profile": "pwdsim.profile",
    "Rates": "pwdsim.profile",
    "Diagnostic": "pwdsim.diagnostics",
    "Settings": "pwdsim.settings",
    "load_settings": "pwdsim.settings",
    "PwdsimError": "pwdsim.errors",
    "ProfileError": "pwdsim.errors",
    "SettingsError": "pwdsim.errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pwdsim' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
