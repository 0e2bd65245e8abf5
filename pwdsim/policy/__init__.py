"""Stage 3, policies: a strategy as a file a robot can load, and its exact value on a profile.

Right after ``sim`` (it reads the exact solvers to export their policies and to value a
policy exactly) and before ``data`` (whose logs record the policy and each action's
probability). The format and its loader (``format``, ``positions``, ``schema``) import
neither ``pwdsim.sim`` nor numba nor scipy: the robot runtime (``pwdsim.robot``) loads
policies through them on a robot's small computer.

The interface other code is written against (docs/robot.md is the guide)::

    from pwdsim.policy import load_policy, exact_value, export_policy
    policy = load_policy("mrs-k.policy.json")      # PolicyError with FILE:LINE:COL lines
    policy.ref                                     # "ID@sha256:HEX": the log's `policy` column
    policy.probabilities(turn=1, last_outcome="Q", engagement=None, belief=None)  # (A,)
    policy.propensities(rows_of_one_session)       # each logged action's probability
    tracker = policy.tracker(); tracker.see(readings); tracker.probabilities()
    tracker.advance(action_index, "RR")            # outcomes NF, RR, IR, NR
    exact_value(policy, profile)                   # the exact expected session return (float)
    document = export_policy(profile, settings, "belief", explore=0.05)  # a dict; write it
                                                   # with pwdsim.policy.format.policy_text

``pwdsim.policy.format``'s docstring is the file format, field by field, and the API in full;
``pwdsim.policy.schema.policy_schema()`` its JSON Schema. Names are imported on first use.
"""

from __future__ import annotations

_EXPORTS = {
    "Policy": "pwdsim.policy.format",
    "Tracker": "pwdsim.policy.format",
    "load_policy": "pwdsim.policy.format",
    "parse_policy": "pwdsim.policy.format",
    "outcome_of": "pwdsim.policy.format",
    "policy_text": "pwdsim.policy.format",
    "policy_schema": "pwdsim.policy.schema",
    "export_policy": "pwdsim.policy.export",
    "exact_value": "pwdsim.policy.exact",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    import importlib

    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pwdsim.policy' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted(__all__)
