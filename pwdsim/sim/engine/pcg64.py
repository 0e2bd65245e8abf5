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
(``pwdsim.sim.engine.seeding.pcg64_state``), advanced in compiled code, and put back
(``pwdsim.sim.engine.seeding.set_pcg64_state``), so that the ``Generator`` ends exactly where one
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


# numpy's SeedSequence constants (numpy/random/bit_generator.pyx), for ``replica_states``.
_INIT_A = 0x43B0D7E5
_MULT_A = 0x931E8875
_INIT_B = 0x8B51F9DD
_MULT_B = 0x58F38DED
_MIX_MULT_L = 0xCA01F9DD
_MIX_MULT_R = 0x4973F715
_MASK32 = 0xFFFFFFFF


@njit(cache=True, inline="always")
def _hashmix(value, h):
    """SeedSequence's ``hashmix``: returns ``(mixed value, next hash constant)`` (32 bits
    each, held in uint64)."""
    mask = np.uint64(_MASK32)
    value = (value ^ h) & mask
    h = (h * np.uint64(_MULT_A)) & mask
    value = (value * h) & mask
    return value ^ (value >> np.uint64(16)), h


@njit(cache=True, inline="always")
def _mix(x, y):
    """SeedSequence's ``mix`` of two 32-bit words."""
    mask = np.uint64(_MASK32)
    r = (np.uint64(_MIX_MULT_L) * x - np.uint64(_MIX_MULT_R) * y) & mask
    return r ^ (r >> np.uint64(16))


@njit(cache=True, nogil=True)
def replica_states(run_words, start, out):
    """The PCG64 states of replicas ``start..start+n-1`` into ``out`` (n, 4) uint64, as
    ``(state_hi, state_lo, inc_hi, inc_lo)``: what
    ``numpy.random.PCG64(SeedSequence(entropy=seed, spawn_key=(k,)))`` holds, without making
    either (``pwdsim.sim.engine.seeding.replica_generator`` takes about 20 us a replica in Python,
    this a fraction of a microsecond). ``run_words`` (W,) uint64: the root seed's 32-bit
    words, least significant first, padded with zeros to at least 4
    (``pwdsim.sim.engine.seeding.entropy_words``). SeedSequence's pool mixing and ``generate_state(4,
    uint64)``, then numpy's PCG64 seeding; a test checks both against numpy."""
    mask = np.uint64(_MASK32)
    n_run = run_words.shape[0]
    entropy = np.empty(n_run + 2, dtype=np.uint64)
    entropy[:n_run] = run_words
    pool = np.empty(4, dtype=np.uint64)
    words = np.empty(8, dtype=np.uint64)
    for i in range(out.shape[0]):
        k = np.uint64(start + i)
        n = n_run + 1
        entropy[n_run] = k & mask
        if k >> np.uint64(32):
            entropy[n_run + 1] = k >> np.uint64(32)
            n += 1
        h = np.uint64(_INIT_A)
        for j in range(4):
            pool[j], h = _hashmix(entropy[j], h)
        for src in range(4):
            for dst in range(4):
                if src != dst:
                    v, h = _hashmix(pool[src], h)
                    pool[dst] = _mix(pool[dst], v)
        for src in range(4, n):
            for dst in range(4):
                v, h = _hashmix(entropy[src], h)
                pool[dst] = _mix(pool[dst], v)
        hb = np.uint64(_INIT_B)
        for j in range(8):
            v = pool[j % 4] ^ hb
            hb = (hb * np.uint64(_MULT_B)) & mask
            v = (v * hb) & mask
            words[j] = v ^ (v >> np.uint64(16))
        # generate_state(4, uint64): little-endian pairs; PCG64 seed = (w0, w1), inc = (w2, w3)
        init_hi = words[0] | (words[1] << np.uint64(32))
        init_lo = words[2] | (words[3] << np.uint64(32))
        seq_hi = words[4] | (words[5] << np.uint64(32))
        seq_lo = words[6] | (words[7] << np.uint64(32))
        inc_hi = (seq_hi << np.uint64(1)) | (seq_lo >> np.uint64(63))
        inc_lo = (seq_lo << np.uint64(1)) | np.uint64(1)
        # pcg_setseq_128_srandom_r: state 0, one step (state = inc), add the seed, one step
        lo = inc_lo + init_lo
        hi = inc_hi + init_hi + np.uint64(1 if lo < inc_lo else 0)
        hi, lo = _step(hi, lo, inc_hi, inc_lo)
        out[i, 0] = hi
        out[i, 1] = lo
        out[i, 2] = inc_hi
        out[i, 3] = inc_lo
