"""Hot loops compiled twice: serial for small work, parallel (prange) for large.

A parallel launch costs tens of microseconds, and far more when another process holds a
core (threads wait for each other at every loop); for a few thousand pairs the serial
loop is faster. Both versions come from the same Python function, and every parallel
loop writes independent rows in a fixed order, so the two give bitwise identical results.

Pair passes are streamed: the pairs are taken in chunks of PAIR_CHUNK; each chunk's pair
terms are computed in parallel into a chunk buffer, then added to both particles of each
pair by one thread in pair order. Every particle thus sums its pair terms in pair order,
the order of a per-particle gather over rows sorted by pair index, for any thread count,
and no per-pair array outlives its chunk.
"""
import types

import numba

__all__ = ["hot_loop", "PARALLEL_MIN_WORK", "PAIR_CHUNK"]

#: Loops over fewer items than this run serially.
PARALLEL_MIN_WORK = 20000

#: Pairs per chunk of a streamed pair pass (a chunk's buffers stay within the L2/L3 cache).
PAIR_CHUNK = 32768


class HotLoop:
    """A serial and a parallel compilation of one kernel.

    Called as ``kernel(work, *args)``: ``work`` (the number of loop items, e.g. pairs)
    picks the version, ``args`` are the kernel's own arguments.
    """

    def __init__(self, func):
        self.py_func = func
        self.parallel = numba.njit(cache=True, parallel=True)(func)
        twin = types.FunctionType(func.__code__, func.__globals__, func.__name__ + "_serial",
                                  func.__defaults__, func.__closure__)
        twin.__qualname__ = func.__qualname__ + "_serial"
        self.serial = numba.njit(cache=True)(twin)
        self.__doc__ = func.__doc__
        self.__name__ = func.__name__
        self.__wrapped__ = func

    def __call__(self, work, *args):
        if work >= PARALLEL_MIN_WORK and numba.get_num_threads() > 1:
            return self.parallel(*args)
        return self.serial(*args)


def hot_loop(func):
    """Decorator: compile ``func`` serially and in parallel (see :class:`HotLoop`)."""
    return HotLoop(func)
