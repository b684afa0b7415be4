"""Gymnasium's seeded generator, built in about 3 us instead of 13-20 (issue 12: resets).

``gymnasium.utils.seeding.np_random(seed)`` builds ``Generator(PCG64(SeedSequence(seed)))``.
Almost all of its cost is numpy's ``SeedSequence`` hashing the seed into the four 64-bit words
``PCG64`` is seeded with (``generate_state(4, uint64)``, 6-7 us on this machine) and building
the ``SeedSequence`` itself. :func:`np_random` computes the same four words with a compiled
copy of that hash (numpy's ``SeedSequence`` with pool size 4, no spawn key: ``mix_entropy``
and ``generate_state`` of ``numpy/random/bit_generator.pyx``) and hands them to ``PCG64``
through a seed sequence that builds numpy's own ``SeedSequence(seed)`` only when something
else asks for it (``spawn``, ``entropy``, pickling). The generator is the one Gymnasium
builds, draw for draw (``tests/test_envs_seeding.py`` compares the streams over seeds from 0
to 2**64 - 1); the returned seed is Gymnasium's (the seed itself). Seeds of 2**64 and more,
which numpy hashes from three or more 32-bit words, go through Gymnasium's function.
"""

from __future__ import annotations

import numba
import numpy as np
from gymnasium.utils import seeding as _gym_seeding
from numpy.random.bit_generator import ISpawnableSeedSequence

__all__ = ["np_random"]

_M32 = np.uint64(0xFFFFFFFF)
_INIT_A = np.uint64(0x43B0D7E5)
_MULT_A = np.uint64(0x931E8875)
_INIT_B = np.uint64(0x8B51F9DD)
_MULT_B = np.uint64(0x58F38DED)
_MIX_MULT_L = np.uint64(0xCA01F9DD)
_MIX_MULT_R = np.uint64(0x4973F715)
_XSHIFT = np.uint64(16)
_SHIFT32 = np.uint64(32)
_POOL = 4


@numba.njit(cache=True)
def _hashmix(value, hash_const):
    """numpy's ``hashmix`` on 32-bit words held in uint64: ``(value', hash_const')``."""
    value = (value ^ hash_const) & _M32
    hash_const = (hash_const * _MULT_A) & _M32
    value = (value * hash_const) & _M32
    value ^= value >> _XSHIFT
    return value, hash_const


@numba.njit(cache=True)
def _mix(x, y):
    result = (_MIX_MULT_L * x - _MIX_MULT_R * y) & _M32
    result ^= result >> _XSHIFT
    return result


@numba.njit(cache=True)
def _pcg64_words(seed):
    """``SeedSequence(seed).generate_state(4, np.uint64)`` for ``0 <= seed < 2**64`` (an int64
    below 2**63, else a uint64)."""
    seed = np.uint64(seed)
    entropy = np.zeros(2, dtype=np.uint64)
    entropy[0] = seed & _M32
    entropy[1] = seed >> _SHIFT32
    n_entropy = 2 if entropy[1] != np.uint64(0) else 1
    pool = np.zeros(_POOL, dtype=np.uint64)
    hc = _INIT_A
    for i in range(_POOL):
        v = entropy[i] if i < n_entropy else np.uint64(0)
        pool[i], hc = _hashmix(v, hc)
    for i_src in range(_POOL):
        for i_dst in range(_POOL):
            if i_src != i_dst:
                h, hc = _hashmix(pool[i_src], hc)
                pool[i_dst] = _mix(pool[i_dst], h)
    out = np.zeros(4, dtype=np.uint64)
    hb = _INIT_B
    for i in range(8):
        d = (pool[i % _POOL] ^ hb) & _M32
        hb = (hb * _MULT_B) & _M32
        d = (d * hb) & _M32
        d ^= d >> _XSHIFT
        if i % 2 == 0:
            out[i // 2] = d
        else:
            out[i // 2] |= d << _SHIFT32
    return out


class _LazySeedSequence(ISpawnableSeedSequence):
    """The seed sequence of a fast-seeded ``PCG64``: the words it was seeded with, and numpy's
    ``SeedSequence(seed)`` built on first use for anything else."""

    __slots__ = ("_seed", "_words", "_real")

    def __init__(self, seed: int, words: np.ndarray):
        self._seed = seed
        self._words = words
        self._real = None

    def _sequence(self) -> np.random.SeedSequence:
        if self._real is None:
            self._real = np.random.SeedSequence(self._seed)
        return self._real

    def generate_state(self, n_words, dtype=np.uint32):
        words = self._words
        if words is not None and n_words == 4 and (dtype is np.uint64
                                                   or np.dtype(dtype) == np.uint64):
            self._words = None  # handed over once; numpy's sequence gives the same again
            return words
        return self._sequence().generate_state(n_words, dtype)

    def spawn(self, n_children):
        return self._sequence().spawn(n_children)

    def __getattr__(self, name):  # entropy, spawn_key, pool_size, n_children_spawned, ...
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self._sequence(), name)

    def __reduce__(self):
        return self._sequence().__reduce__()

    def __repr__(self):
        return repr(self._sequence())


def np_random(seed: int | None = None) -> tuple[np.random.Generator, int]:
    """``gymnasium.utils.seeding.np_random`` (same generator, same returned seed), fast for
    seeds in ``[0, 2**64)``; anything else (``None``, larger seeds, invalid seeds and their
    errors) is Gymnasium's function itself."""
    if type(seed) is not int or not 0 <= seed < 2 ** 64:  # None, big seeds, bad seeds' errors
        return _gym_seeding.np_random(seed)
    words = _pcg64_words(seed if seed < 2 ** 63 else np.uint64(seed))
    return np.random.Generator(np.random.PCG64(_LazySeedSequence(seed, words))), seed
