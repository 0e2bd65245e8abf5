"""pwdsim: simulated dialogues between a social robot and people living with dementia.

The Python API in brief (the CLI is a thin layer over it; docs/architecture.md maps the
package)::

    import pwdsim
    profile = pwdsim.load_profile("moderate")          # a built-in name or a path
    reports = pwdsim.check_paths(["users/"])           # every diagnostic, with lines
    settings = pwdsim.Settings(epochs=50)              # the paper's defaults, overridable
    solutions = pwdsim.solve(profile, settings)        # the exact optimum, per engagement level
    result = pwdsim.train(profile, settings, "high")   # the paper's experiment, many replicas
    comparison = pwdsim.compare([profile], settings)   # every learner side by side

Names are imported on first use, so that ``import pwdsim`` stays fast (no numpy, no numba).
"""

from __future__ import annotations

__version__ = "0.1.0"

#: The public API: name -> the module that defines it.
_EXPORTS = {
    "load_profile": "pwdsim.profiles.check",
    "check_file": "pwdsim.profiles.check",
    "check_paths": "pwdsim.profiles.check",
    "Report": "pwdsim.profiles.check",
    "Profile": "pwdsim.profiles.model",
    "Rates": "pwdsim.profiles.model",
    "Diagnostic": "pwdsim.profiles.diagnostics",
    "Settings": "pwdsim.sim.settings",
    "load_settings": "pwdsim.sim.settings_file",
    "solve": "pwdsim.sim.exact.solve",
    "train": "pwdsim.sim.experiment",
    "compare": "pwdsim.sim.compare",
    "PwdsimError": "pwdsim.errors",
    "ProfileError": "pwdsim.errors",
    "SettingsError": "pwdsim.errors",
    "ResultsError": "pwdsim.errors",
}

#: Subpackages reachable as attributes (``pwdsim.gym`` needs ``pip install '.[gym]'``).
_SUBPACKAGES = ("profiles", "sim", "policy", "results", "report", "gym")

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    import importlib

    if name in _SUBPACKAGES:
        return importlib.import_module(f"pwdsim.{name}")
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pwdsim' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted([*__all__, *_SUBPACKAGES])
