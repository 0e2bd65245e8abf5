"""How the compiled kernel calls a learner: by the type of the parameters it is given.

``select(params, ...)`` and ``update(params, ...)`` are numba overloads: when the kernel is
compiled for a learner's ``Params`` class, they resolve, at compile time, to that learner's
functions and are inlined, so a step costs no dispatch at all and the kernel caches once per
learner.
"""

from __future__ import annotations

from numba.extending import overload

from pwdsim.sim.learners import LEARNERS, load


def _learner_of(params_type):
    """The module of the learner whose ``Params`` class ``params_type`` (a numba type) is."""
    cls = getattr(params_type, "instance_class", None)
    for name in LEARNERS:
        module = load(name)
        if module.Params is cls:
            return module
    raise TypeError(f"{params_type} is not the Params of a registered learner")


def select(params, q, stats, s, rng):
    """The action the learner of ``params`` takes in state ``s`` (compiled code only)."""
    raise NotImplementedError("pwdsim.sim.learners.dispatch.select runs only in compiled code")


def update(params, q, stats, s, a, r, s2, done):
    """The learner of ``params`` learns from (s, a, r, s2); returns its change to q[s, a]."""
    raise NotImplementedError("pwdsim.sim.learners.dispatch.update runs only in compiled code")


@overload(select, inline="always", jit_options={"cache": True})
def _select(params, q, stats, s, rng):
    fn = _learner_of(params).select

    def impl(params, q, stats, s, rng):
        return fn(q, stats, s, params, rng)

    return impl


@overload(update, inline="always", jit_options={"cache": True})
def _update(params, q, stats, s, a, r, s2, done):
    fn = _learner_of(params).update

    def impl(params, q, stats, s, a, r, s2, done):
        return fn(q, stats, s, a, r, s2, done, params)

    return impl


def select_advised(params, q, stats, s, suggestion, consistency, rng):
    """The action the learner of ``params`` takes in state ``s`` when the caregiver suggests
    ``suggestion``, which it trusts to be the best action with probability ``consistency``
    (compiled code only). A learner without its own ``select_advised`` ignores the
    suggestion (``pwdsim.sim.jobs.make_job`` refuses advice for it: ``ADVICE``)."""
    raise NotImplementedError("pwdsim.sim.learners.dispatch.select_advised runs only in "
                              "compiled code")


@overload(select_advised, inline="always", jit_options={"cache": True})
def _select_advised(params, q, stats, s, suggestion, consistency, rng):
    module = _learner_of(params)
    advised = getattr(module, "select_advised", None)
    if advised is None:
        plain = module.select

        def ignore(params, q, stats, s, suggestion, consistency, rng):
            return plain(q, stats, s, params, rng)

        return ignore

    def impl(params, q, stats, s, suggestion, consistency, rng):
        return advised(q, stats, s, suggestion, consistency, params, rng)

    return impl
