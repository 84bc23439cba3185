"""Time gsph.neighbours.find_pairs against scipy's cKDTree.query_pairs.

Uniform random points in the periodic unit cube, reach chosen for about
100 neighbours per particle.  Each timing is the median of 5 runs after a
warm-up call (which also triggers the Numba compilation).  cKDTree is timed
for building the tree plus ``query_pairs(..., output_type="ndarray")``; it
returns only the index pairs.  find_pairs is timed twice: the pair list
(i, j, dx, r), and the pair list plus its per-particle CSR view (which
PairList builds on first access).

Run: ``python benchmarks/neighbours_vs_ckdtree.py``
"""

import time

import numba
import numpy as np
from scipy.spatial import cKDTree

from gsph.neighbours import find_pairs


def median_time(func, repeats=5):
    """Median wall time of `repeats` calls of `func` (after one warm-up)."""
    func()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main():
    rng = np.random.default_rng(12345)
    print(f"numba threads: {numba.get_num_threads()}")
    print(f"{'N':>8} {'pairs':>10} {'cKDTree':>9} {'pairs':>9} {'ratio':>6} "
          f"{'pairs+CSR':>10} {'ratio':>6}   (seconds; ratio = cKDTree / ours)")
    for n in (10_000, 100_000):
        pos = rng.random((n, 3))
        h = (100.0 / (4.0 / 3.0 * np.pi * n)) ** (1.0 / 3.0)
        reach = np.full(n, h)
        lo, hi = np.zeros(3), np.ones(3)

        def ours():
            return find_pairs(pos, reach, 3, lo, hi, (True, True, True))

        def ours_csr():
            pl = ours()
            pl.offsets  # materialise the CSR view
            return pl

        def scipy_tree():
            return cKDTree(pos, boxsize=1.0).query_pairs(h, output_type="ndarray")

        n_ours = ours().n_pairs
        n_ref = len(scipy_tree())
        if n_ours != n_ref:
            raise RuntimeError(f"pair counts differ: {n_ours} vs {n_ref}")
        t_ref = median_time(scipy_tree)
        t_pairs = median_time(ours)
        t_csr = median_time(ours_csr)
        print(f"{n:>8} {n_ours:>10} {t_ref:>9.4f} {t_pairs:>9.4f} "
              f"{t_ref / t_pairs:>6.2f} {t_csr:>10.4f} {t_ref / t_csr:>6.2f}")


if __name__ == "__main__":
    main()
