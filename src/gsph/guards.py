"""Run guards of :meth:`gsph.Simulation.run`: a step whose state has drifted in energy or
whose smoothing lengths have collapsed stops the run with :class:`gsph.SimulationError`
(the step is then undone, so the checkpoint written is the last state that passed)."""
import numpy as np

__all__ = ["check_guards"]


def check_guards(sim, radiated=0.0):
    """Raise SimulationError if the state a step of ``sim`` reached has gone wrong:
    E_tot + E_radiated has drifted from its initial value by more than ``energy_tol`` of
    E_kin + E_th + abs(E_pot) at the start, or a smoothing length is below the collapse floor
    (``h_min``, or the median h over ``sim.COLLAPSE_CONTRAST ** (1/d)``). ``radiated``: the
    energy the cooling took out in the step, not yet in ``E_radiated``."""
    from .simulation import SimulationError

    energy_tol, h_min = sim._guards or (sim.ENERGY_TOL, None)
    m, d = sim.mass, sim.dim
    i = int(np.argmin(sim.h))
    where = (f"particle {i} (id {sim.ids[i]}, at {sim.pos[i, :d].tolist()}, h = "
             f"{sim.h[i]:.3e}, u = {sim.u[i]:.3e})")
    if sim.hydro is not None and h_min != 0:
        floor = h_min if h_min is not None else \
            float(np.median(sim.h)) * sim.COLLAPSE_CONTRAST ** (-1.0 / d)
        if sim.h[i] < floor:
            length = sim.units.unit_string("length", d)
            what = "h_min" if h_min is not None else \
                f"the median h / {sim.COLLAPSE_CONTRAST:g}^(1/{d})"
            raise SimulationError(
                f"the smoothing length of {where} collapsed below "
                f"{f'{floor:.3e} {length}'.strip()} ({what}) in the step from t = "
                f"{sim._time_text(sim.time)}: its particles clump far inside their "
                "kernels. With the adaptive softening use gsph.gravity.Tree(dh_terms=True) "
                "with gsph.hydro.Godunov(energy_split=\"kernel\") (and grad_h=True for "
                "the Gaussian kernel), or a fixed softening, "
                "gsph.gravity.Tree(softening=...), or pass a smaller h_min to run() "
                "(0 turns the guard off)")
    if energy_tol is None:
        return
    start = sim._history[0]
    e0, scale = start[7] + start[9], start[5] + start[6] + abs(start[8])
    e = (0.5 * float(np.sum(m * np.einsum("ij,ij->i", sim.vel, sim.vel)))
         + float(np.sum(m * sim.u)) + sim.E_radiated + radiated
         + (0.5 * float(np.sum(m * sim._g_phi)) if sim.gravity is not None else 0.0))
    drift = abs(e - e0) / scale
    if drift > energy_tol:
        energy = sim.units.unit_string("energy", d)
        raise SimulationError(
            f"the total energy drifted by {drift:.3e} of E_kin + E_th + |E_pot| at the "
            f"start ({f'{scale:.6g} {energy}'.strip()}) in the step from t = "
            f"{sim._time_text(sim.time)}: E_tot + E_radiated = {e:.6g}, was {e0:.6g}, "
            f"above energy_tol = {energy_tol:g}; the smallest h is that of {where}. Try "
            "a smaller cfl, gravity with dh_terms=True (with Godunov(energy_split=\"kernel\") "
            "where a clump forms) or a fixed softening, or pass a larger energy_tol to "
            "run() (None turns the guard off)")
