"""numpy's PCG64 generator inlined into compiled code: the same doubles, without a call each.

numba's ``rng.random()`` calls the generator through a function pointer for every draw (it
cannot be inlined), and in Q-learning's kernel that call was half the time of an episode
(measured: 15.5 M episodes per second with the draws, 30 M with the same uniforms read from
memory). numpy's PCG64 is a 128-bit linear congruential generator with a fixed multiplier and
an output permutation (XSL-RR); written here as an LLVM 128-bit multiply, it is a few
instructions that the compiler keeps in registers. Hand-written because no library offers an
inlinable PCG64 for numba; it is checked against numpy's own stream in the tests
(``tests/test_engine.py``), value for value.

A generator's state is taken out of a ``numpy.random.Generator``
(``pwdsim.sim.seeding.pcg64_state``), advanced in compiled code, and put back
(``pwdsim.sim.seeding.set_pcg64_state``), so that the ``Generator`` ends exactly where one
``rng.random()`` per draw would have left it.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from pwdsim.sim.jit import njit

#: numpy's ``PCG_DEFAULT_MULTIPLIER_128`` (numpy/random/src/pcg64/pcg64.h).
MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341

@intrinsic
def _step(typingctx, hi, lo, inc_hi, inc_lo):
    """The 128-bit LCG step ``state * MULTIPLIER + inc`` (mod 2**128) on 64-bit halves."""
    sig = types.UniTuple(types.uint64, 2)(types.uint64, types.uint64, types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        wide, half = ir.IntType(128), ir.IntType(64)
        sixty_four = ir.Constant(wide, 64)

        def join(h, l):
            return builder.or_(builder.shl(builder.zext(h, wide), sixty_four),
                               builder.zext(l, wide))

        new = builder.add(builder.mul(join(args[0], args[1]), ir.Constant(wide, MULTIPLIER)),
                          join(args[2], args[3]))
        high = builder.trunc(builder.lshr(new, sixty_four), half)
        return context.make_tuple(builder, signature.return_type, (high, builder.trunc(new, half)))

    return sig, codegen


@njit(cache=True, inline="always")
def advance(hi, lo, inc_hi, inc_lo):
    """One draw: the next state ``(hi, lo)`` and its double in [0, 1), as numpy's
    ``pcg64_next64`` (step, then XSL-RR output) and ``next_double`` (top 53 bits) give it."""
    hi, lo = _step(hi, lo, inc_hi, inc_lo)
    x = hi ^ lo
    rot = hi >> np.uint64(58)
    out = (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63)))
    return hi, lo, np.float64(out >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def fill(state, out):
    """Fill ``out`` (n,) with the next n doubles of ``state`` (4,) uint64, advancing it (for
    testing against numpy, and for the benchmark's rate of the generator)."""
    hi, lo = state[0], state[1]
    for i in range(out.shape[0]):
        hi, lo, out[i] = advance(hi, lo, state[2], state[3])
    state[0] = hi
    state[1] = lo
