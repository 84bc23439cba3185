"""The computational box: periodic, reflecting-wall or open in each dimension.

Walls are mirror boundaries: every particle within reach of a wall gets a ghost, its mirror
image with the normal velocity reversed (Monaghan 2005, Rep. Prog. Phys. 68, 1703, §5.4).
Ghosts carry the density, pressure, sound speed and (mirrored) gradients of their parent,
so second-order reconstruction next to a wall sees a symmetric flow and the wall's Riemann
problem has v* = 0 exactly (the solvers are bitwise mirror-symmetric).
"""
import numpy as np

from .units import _astropy, has_units

__all__ = ["Box"]


class Box:
    """Axis-aligned box ``[lo, hi)`` with a boundary kind per dimension.

    Parameters
    ----------
    lo, hi : sequence of float, or Quantity
        Lower and upper corners, one value per dimension: lengths as astropy Quantities
        or unyt arrays in any unit (``[0, 0] * u.pc``), converted to code units when the
        box joins a :class:`gsph.Scene` (with the particles' unit system), or bare numbers,
        which are code units and accepted only with dimensionless particles.
    periodic : bool or sequence of bool
        Periodic dimensions.
    walls : bool or sequence of bool
        Reflecting (mirror) walls. A dimension that is neither periodic nor walled is open.

    Examples
    --------
    >>> Box([0, 0], [1, 1], periodic=True).dim
    2
    """

    def __init__(self, lo, hi, periodic=False, walls=False):
        self.quantity = None
        self._code_units = False  # bare numbers: code units once in_units has checked
        if has_units(lo) or has_units(hi):
            if not (has_units(lo) and has_units(hi)):
                raise ValueError("give both lo and hi with units, or neither")
            lo, hi = _astropy(lo), _astropy(hi)
            for name, q in (("lo", lo), ("hi", hi)):
                if q.unit.physical_type != "length":
                    raise ValueError(f"box {name} must be a length (e.g. [0, 0] * u.pc), got "
                                     f"{q.unit} ({q.unit.physical_type})")
            self.quantity = (lo, hi)
            lo, hi = lo.value, hi.to_value(lo.unit)
        lo = np.atleast_1d(np.asarray(lo, dtype=float))
        hi = np.atleast_1d(np.asarray(hi, dtype=float))
        if lo.ndim != 1 or lo.shape != hi.shape or not 1 <= lo.size <= 3:
            raise ValueError(f"lo and hi must be sequences of 1-3 numbers of equal length, "
                             f"got {lo.tolist()} and {hi.tolist()}")
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
            raise ValueError(f"the box needs finite lo < hi in every dimension, "
                             f"got lo={lo.tolist()} hi={hi.tolist()}")
        dim = lo.size
        self.dim = dim
        self.lo = np.zeros(3)
        self.hi = np.ones(3)
        self.lo[:dim] = lo
        self.hi[:dim] = hi
        self.periodic = self._flags(periodic, "periodic")
        self.walls = self._flags(walls, "walls")
        both = self.periodic & self.walls
        if both.any():
            raise ValueError(f"dimension {int(np.argmax(both))} cannot be both periodic and walled")

    def in_units(self, units):
        """This box in the code units of ``units`` (a :class:`gsph.UnitSystem`): a new Box
        if it was given with units; ValueError for bare numbers beside units (except for a
        box that is in code units already, from :meth:`from_config` or this method)."""
        if self.quantity is None:
            if not (units.dimensionless or self._code_units):
                raise ValueError(f"the box corners {self.lo[:self.dim].tolist()} .. "
                                 f"{self.hi[:self.dim].tolist()} are bare numbers but the "
                                 f"particles have units ({units!r}): give lo and hi as "
                                 "lengths, e.g. gsph.Box([0, 0] * u.pc, [1, 1] * u.pc)")
            return self
        lo, hi = (units.to_code(q, "length", name=n) for q, n in zip(self.quantity,
                                                                     ("box lo", "box hi")))
        return Box._in_code_units(lo, hi, periodic=self.periodic[:self.dim],
                                  walls=self.walls[:self.dim])

    @classmethod
    def _in_code_units(cls, lo, hi, **kinds):
        """A box whose bare numbers are known to be code units (any unit system)."""
        box = cls(lo, hi, **kinds)
        box._code_units = True
        return box

    def _flags(self, value, name):
        flags = np.zeros(3, dtype=bool)
        v = np.atleast_1d(np.asarray(value, dtype=bool))
        if v.size == 1:
            flags[:self.dim] = v[0]
        elif v.size == self.dim:
            flags[:self.dim] = v
        else:
            raise ValueError(f"{name} needs 1 or {self.dim} values, got {v.size}")
        return flags

    @property
    def length(self):
        """Edge lengths (3,)."""
        return self.hi - self.lo

    @property
    def volume(self):
        """Volume (length, area) of the box in its ``dim`` dimensions."""
        return float(np.prod(self.length[:self.dim]))

    def kinds(self):
        """Boundary kind of each dimension: 'periodic', 'wall' or 'open'."""
        return ["periodic" if p else "wall" if w else "open"
                for p, w in zip(self.periodic[:self.dim], self.walls[:self.dim])]

    def contains(self, pos):
        """Mask of particles inside the box in its periodic and walled dimensions."""
        inside = np.ones(len(pos), dtype=bool)
        for d in range(self.dim):
            if self.periodic[d] or self.walls[d]:
                inside &= (pos[:, d] >= self.lo[d]) & (pos[:, d] <= self.hi[d])
        return inside

    def wrap(self, pos, vel):
        """Put particles back into the box in place: periodic wrap, reflection at walls."""
        for d in range(self.dim):
            lo, hi = self.lo[d], self.hi[d]
            if self.periodic[d]:
                x = pos[:, d]
                out = (x < lo) | (x >= hi)
                if out.any():
                    x[out] = lo + np.mod(x[out] - lo, hi - lo)
            elif self.walls[d]:
                for side, bad in ((lo, pos[:, d] < lo), (hi, pos[:, d] > hi)):
                    if bad.any():
                        pos[bad, d] = 2.0 * side - pos[bad, d]
                        vel[bad, d] = -vel[bad, d]

    def ghosts(self, pos, vel, margin):
        """Mirror ghosts of the particles within ``margin`` of a wall (corners included).

        Returns ``(gpos, gvel, parent, flip)``: positions and velocities of the ghosts,
        the index of the real particle each one copies, and the (G, 3) sign of each axis
        under the reflection (for mirroring vectors and tensors).
        """
        n = len(pos)
        P = pos
        V = vel
        parent = np.arange(n)
        flip = np.ones((n, 3))
        for d in range(self.dim):
            if not self.walls[d]:
                continue
            new = []
            for side, near in ((self.lo[d], P[:, d] - self.lo[d] < margin),
                               (self.hi[d], self.hi[d] - P[:, d] < margin)):
                idx = np.flatnonzero(near)
                gp = P[idx].copy()
                gp[:, d] = 2.0 * side - gp[:, d]
                gv = V[idx].copy()
                gv[:, d] = -gv[:, d]
                gf = flip[idx].copy()
                gf[:, d] = -gf[:, d]
                new.append((gp, gv, parent[idx], gf))
            P = np.concatenate([P] + [g[0] for g in new])
            V = np.concatenate([V] + [g[1] for g in new])
            parent = np.concatenate([parent] + [g[2] for g in new])
            flip = np.concatenate([flip] + [g[3] for g in new])
        return P[n:], V[n:], parent[n:], flip[n:]

    def config(self):
        """Plain description (for snapshots and checkpoints)."""
        return dict(lo=self.lo[:self.dim].tolist(), hi=self.hi[:self.dim].tolist(),
                    periodic=self.periodic[:self.dim].tolist(),
                    walls=self.walls[:self.dim].tolist())

    @classmethod
    def from_config(cls, cfg):
        """Inverse of :meth:`config` (code units, of any unit system)."""
        return cls._in_code_units(cfg["lo"], cfg["hi"], periodic=cfg["periodic"],
                                  walls=cfg["walls"])

    def __repr__(self):
        return (f"Box(lo={self.lo[:self.dim].tolist()}, hi={self.hi[:self.dim].tolist()}, "
                f"kinds={self.kinds()})")
