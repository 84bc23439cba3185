"""A 1D spherical Lagrangian reference for the Evrard (1988) collapse, independent of SPH.

Evrard's initial state: M = R = G = 1, rho = 1/(2 pi r) for r < 1 (so M(<r) = r^2),
u = 0.05, v = 0, gamma = 5/3, vacuum outside. The sphere is cut into equal-mass shells on a
staggered grid: interface radii ``r[k]`` and velocities ``v[k]`` (k = 0 ... N, the centre
r[0] = 0 a reflecting point), zone masses and specific internal energies (j = 0 ... N - 1).

Hydrodynamics: the compatible (energy-conserving) staggered scheme of Caramana, Burton,
Shashkov & Whalen (1998, J. Comput. Phys. 146, 227). The corner force of zone j on its
interface k is ``f_jk = (p_j + q_j) dV_j/dr_k`` (``dV_j/dr_{j+1} = 4 pi r_{j+1}^2``,
``dV_j/dr_j = -4 pi r_j^2``); the zone's internal energy changes by the work of its corner
forces with the time-centred velocity, ``m_j du_j = -dt sum_k f_jk (v_k^n + v_k^{n+1}) / 2``,
so kinetic plus internal energy is conserved to round-off. Forces are evaluated at the
predicted half step (their predictor-corrector). The artificial viscosity ``q`` is the
Kuropatenko form with Christensen's monotonic limiter as used by Caramana, Shashkov &
Whalen (1998, J. Comput. Phys. 144, 70): ``q = (1 - psi) rho (a + sqrt(a^2 + c_lin^2 c^2))
|dv|`` with ``a = c_quad (gamma + 1) |dv| / 4`` in compressing zones (``dv < 0``), ``psi``
the limiter on the ratios of neighbouring velocity gradients, so q vanishes in smooth (and
exactly in homologous) compression and acts in the bounce shock.

Gravity: the mass sits in thin shells at the interfaces (interface k carries half of each
adjacent zone; the centre's half zone is a point mass at r = 0). The exact potential energy
of concentric thin shells is ``E_pot = -G sum_k m_k M_k / r_k`` with ``M_k = M(<k) + m_k/2``
(the interior mass plus half the shell's own: a thin shell feels half of itself), which is
the mass inside the zone boundary for interior shells and ``1 - m/4`` for the surface
(zones of mass m). Each
term depends on r_k alone (shells keep their order), so its discrete gradient
``G M_k / (r_k^n r_k^{n+1})`` is exact (LaBudde & Greenspan 1974, J. Comput. Phys. 15,
134; Gonzalez 1996, J. Nonlinear Sci. 6, 449): with it the kick is solved in closed form
(a quadratic for r^{n+1}) and the gravitational work equals -Delta E_pot. The scheme is
second order in dt and conserves E_kin + E_th + E_pot to round-off; its accuracy is
checked by the shell count and the time step (``--cfl``), not by the energy.

Time step: ``dt = cfl * min(dr_j / (c_j + 2 |dv_j|), sqrt(dr / |a_k|),
0.1 sqrt(r_k^3 / (G M_k)))`` (sound and viscous signal, acceleration, free fall), growing
by at most 25% a step; a step that would invert a shell or make u negative is halved.

    python benchmarks/evrard_reference.py [--shells 2000 4000 8000] [--cfl 0.25]
    python benchmarks/evrard_reference.py --plot    # redraw the figure from the JSON

writes docs/benchmarks/evrard_reference.json (energies of each shell count on a common
time grid, peaks, conservation, wall time, options) and docs/benchmarks/evrard_reference.png.
:func:`load_reference` returns the finest run's curves for comparison figures.

Measured (2000, 4000, 8000, 16000 shells, cfl 0.25): max E_th = 1.7612, 1.7622, 1.7627,
1.7629 at t = 1.065; max E_kin = 0.4512 ... 0.4519 at t = 0.877; min E_pot = -2.5470 ...
-2.5494 at t = 1.046; first order in the shell count (the differences halve), so the
16000-shell peaks lie within 2e-4 of the extrapolated limit; half the time step changes
them by < 3e-6; max abs(E_tot/E_0 - 1) = 8e-14.
"""
import argparse
import json
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
JSON = ROOT / "docs" / "benchmarks" / "evrard_reference.json"
ENERGIES = ("E_th", "E_kin", "E_pot", "E_tot")
FOUR_PI = 4.0 * np.pi


@numba.njit(cache=True)
def _zones(r, v, u, mz, gamma, c_quad, c_lin, p_tot, rho, cs, grad):
    """Density, sound speed and pressure plus viscosity ``p_tot`` of every zone."""
    n = mz.size
    for j in range(n):
        a, b = r[j], r[j + 1]
        rho[j] = mz[j] / (FOUR_PI / 3.0 * (b - a) * (a * a + a * b + b * b))
        cs[j] = np.sqrt(gamma * (gamma - 1.0) * u[j])
        grad[j] = (v[j + 1] - v[j]) / (b - a)
    for j in range(n):
        dv = v[j + 1] - v[j]
        q = 0.0
        if dv < 0.0:
            # Christensen's limiter: neighbouring gradients, mirrored at the centre (v odd
            # in r) and copied at the surface
            rl = (grad[j - 1] if j > 0 else grad[j]) / grad[j]
            rr = (grad[j + 1] if j < n - 1 else grad[j]) / grad[j]
            psi = max(0.0, min(1.0, 0.5 * (rl + rr), 2.0 * rl, 2.0 * rr))
            a = c_quad * 0.25 * (gamma + 1.0) * abs(dv)
            lin = c_lin * cs[j]
            q = (1.0 - psi) * rho[j] * (a + np.sqrt(a * a + lin * lin)) * abs(dv)
        p_tot[j] = (gamma - 1.0) * rho[j] * u[j] + q


@numba.njit(cache=True)
def _forces(r, p_tot, force):
    """Nodal hydro force, the sum of the corner forces ``p_tot dV/dr`` (vacuum outside)."""
    n = p_tot.size
    force[0] = 0.0
    for k in range(1, n):
        force[k] = FOUR_PI * r[k] * r[k] * (p_tot[k - 1] - p_tot[k])
    force[n] = FOUR_PI * r[n] * r[n] * p_tot[n - 1]


@numba.njit(cache=True)
def _energies(r, v, u, mz, mn, m_grav, G):
    """E_th, E_kin and the thin-shell E_pot = -G sum m_k M_k / r_k."""
    e_th = 0.0
    for j in range(mz.size):
        e_th += mz[j] * u[j]
    e_kin = 0.0
    e_pot = 0.0
    for k in range(1, r.size):
        e_kin += 0.5 * mn[k] * v[k] * v[k]
        e_pot -= G * mn[k] * m_grav[k] / r[k]
    return e_th, e_kin, e_pot


@numba.njit(cache=True)
def _integrate(r, v, u, mz, t_out, gamma, G, c_quad, c_lin, cfl, max_steps,
               energies, radii, extrema):
    """Advance (r, v, u) in place through the times ``t_out``; return (steps, status).

    ``energies[i]`` gets (E_th, E_kin, E_pot, E_tot) at ``t_out[i]``, ``radii[i]`` the
    interface radii when ``radii`` has rows; ``extrema`` gets, over every step, max E_th and
    its time, max E_kin and its time, min E_pot and its time, max abs(E_tot - E_0).
    status: 0 done, 1 ``max_steps`` reached, 2 the step collapsed.
    """
    n = mz.size
    mn = np.zeros(n + 1)  # interface (thin-shell) masses
    for j in range(n):
        mn[j] += 0.5 * mz[j]
        mn[j + 1] += 0.5 * mz[j]
    m_grav = np.zeros(n + 1)  # M_k = mass inside shell k + half its own
    inside = mn[0]
    for k in range(1, n + 1):
        m_grav[k] = inside + 0.5 * mn[k]
        inside += mn[k]
    p_tot, rho, cs, grad = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    p_half, u_half = np.empty(n), np.empty(n)
    force, acc = np.empty(n + 1), np.empty(n + 1)
    r_half, v_half = np.empty(n + 1), np.empty(n + 1)
    r_new, v_bar = np.empty(n + 1), np.empty(n + 1)

    e_th, e_kin, e_pot = _energies(r, v, u, mz, mn, m_grav, G)
    e0 = e_th + e_kin + e_pot
    t = t_out[0]
    extrema[0], extrema[1], extrema[2], extrema[3] = e_th, t, e_kin, t
    extrema[4], extrema[5], extrema[6] = e_pot, t, 0.0
    energies[0, 0], energies[0, 1], energies[0, 2], energies[0, 3] = e_th, e_kin, e_pot, e0
    if radii.shape[0] > 0:
        radii[0, :] = r
    i_out = 1
    steps = 0
    dt_prev = np.inf
    while i_out < t_out.size:
        if steps >= max_steps:
            return steps, 1
        _zones(r, v, u, mz, gamma, c_quad, c_lin, p_tot, rho, cs, grad)
        _forces(r, p_tot, force)
        dt = 1.25 * dt_prev
        for j in range(n):
            dr = r[j + 1] - r[j]
            dt = min(dt, cfl * dr / (cs[j] + 2.0 * abs(v[j + 1] - v[j])))
        acc[0] = 0.0
        for k in range(1, n + 1):
            acc[k] = force[k] / mn[k] - G * m_grav[k] / (r[k] * r[k])
            dr = r[k] - r[k - 1] if k == n else min(r[k] - r[k - 1], r[k + 1] - r[k])
            if acc[k] != 0.0:
                dt = min(dt, cfl * np.sqrt(dr / abs(acc[k])))
            if G > 0.0:
                dt = min(dt, 0.1 * cfl * np.sqrt(r[k] ** 3 / (G * m_grav[k])))
        dt_prev = dt
        dt = min(dt, t_out[i_out] - t)
        while True:  # halve the step until no shell inverts and u stays positive
            if dt < 1e-15 * max(t_out[-1], 1.0):
                return steps, 2
            ok = True
            # predictor: the half-step state and its forces
            for k in range(n + 1):
                r_half[k] = r[k] + 0.5 * dt * v[k]
                v_half[k] = v[k] + 0.5 * dt * acc[k]
            for j in range(n):
                work = FOUR_PI * (r[j + 1] ** 2 * v[j + 1] - r[j] ** 2 * v[j]) * p_tot[j]
                u_half[j] = u[j] - 0.5 * dt * work / mz[j]
                if u_half[j] <= 0.0 or r_half[j + 1] <= r_half[j]:
                    ok = False
            if ok:
                _zones(r_half, v_half, u_half, mz, gamma, c_quad, c_lin, p_half, rho, cs, grad)
                _forces(r_half, p_half, force)
                # corrector: v^{n+1} = v^n + dt (F/m - G M / (r^n r^{n+1})),
                # r^{n+1} = r^n + dt (v^n + v^{n+1}) / 2, a quadratic for r^{n+1} - r^n
                r_new[0], v_bar[0] = 0.0, 0.0
                for k in range(1, n + 1):
                    a_hyd = force[k] / mn[k]
                    d = dt * v[k] + 0.5 * dt * dt * a_hyd
                    big = r[k] + d
                    disc = big * big - 2.0 * dt * dt * G * m_grav[k] / r[k]
                    if disc <= 0.0 or r[k] - d <= 0.0:
                        ok = False
                        break
                    a_tot = a_hyd - G * m_grav[k] / r[k] ** 2
                    v_bar[k] = 2.0 * r[k] * (v[k] + 0.5 * dt * a_tot) / (r[k] - d + np.sqrt(disc))
                    r_new[k] = r[k] + dt * v_bar[k]
                    if r_new[k] <= r_new[k - 1]:
                        ok = False
                        break
            if ok:
                for j in range(n):
                    work = FOUR_PI * (r_half[j + 1] ** 2 * v_bar[j + 1]
                                      - r_half[j] ** 2 * v_bar[j]) * p_half[j]
                    u_half[j] = u[j] - dt * work / mz[j]
                    if u_half[j] <= 0.0:
                        ok = False
            if ok:
                break
            dt *= 0.5
            dt_prev = dt
        for k in range(n + 1):
            v[k] = 2.0 * v_bar[k] - v[k]
            r[k] = r_new[k]
        u[:] = u_half
        t = t_out[i_out] if t_out[i_out] - t <= dt else t + dt
        steps += 1

        e_th, e_kin, e_pot = _energies(r, v, u, mz, mn, m_grav, G)
        e_tot = e_th + e_kin + e_pot
        if e_th > extrema[0]:
            extrema[0], extrema[1] = e_th, t
        if e_kin > extrema[2]:
            extrema[2], extrema[3] = e_kin, t
        if e_pot < extrema[4]:
            extrema[4], extrema[5] = e_pot, t
        extrema[6] = max(extrema[6], abs(e_tot - e0))
        if t == t_out[i_out]:
            energies[i_out, 0], energies[i_out, 1] = e_th, e_kin
            energies[i_out, 2], energies[i_out, 3] = e_pot, e_tot
            if radii.shape[0] > 0:
                radii[i_out, :] = r
            i_out += 1
    return steps, 0


def run(r, m_zone, u, t_out, v=None, gamma=5.0 / 3.0, G=1.0, cfl=0.25, c_quad=1.0,
        c_lin=1.0, keep_radii=False, max_steps=10**7):
    """Evolve a sphere of Lagrangian shells (code units) and record its energies.

    Parameters
    ----------
    r : array_like, shape (N + 1,)
        Interface radii, increasing from ``r[0] = 0`` (the centre).
    m_zone, u : array_like, shape (N,)
        Zone masses and specific internal energies (both > 0).
    t_out : array_like
        Increasing output times, ``t_out[0]`` the start.
    v : array_like, shape (N + 1,), optional
        Interface velocities (default 0; ``v[0]`` must be 0).
    gamma, G : float
        Adiabatic index (> 1) and gravitational constant (>= 0; 0 turns gravity off).
    cfl, c_quad, c_lin : float
        Time-step factor and the quadratic and linear viscosity coefficients.
    keep_radii : bool
        Also return the interface radii at every output time.

    Returns
    -------
    dict
        ``time``, ``E_th``, ``E_kin``, ``E_pot``, ``E_tot`` (arrays over ``t_out``);
        ``peaks`` (max E_th, max E_kin, min E_pot and their times, resolved to the step);
        ``max_rel_energy_error`` (max abs(E_tot - E_0) / abs(E_0) over every step);
        ``steps``, ``wall_s``; the final ``r``, ``v``, ``u``; ``radii`` if asked for.
    """
    r = np.array(r, dtype=np.float64)
    m_zone = np.array(m_zone, dtype=np.float64)
    u = np.array(u, dtype=np.float64)
    t_out = np.array(t_out, dtype=np.float64)
    v = np.zeros_like(r) if v is None else np.array(v, dtype=np.float64)
    n = m_zone.size
    if r.shape != (n + 1,) or u.shape != (n,) or v.shape != (n + 1,) or n < 2:
        raise ValueError(f"need N >= 2 zones with r and v of N + 1 interfaces and u of N zones; "
                         f"got r {r.shape}, v {v.shape}, m_zone {m_zone.shape}, u {u.shape}")
    for name, arr in (("r", r), ("m_zone", m_zone), ("u", u), ("v", v), ("t_out", t_out)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} has non-finite values")
    if r[0] != 0.0 or v[0] != 0.0 or np.any(np.diff(r) <= 0.0):
        raise ValueError("r must increase from r[0] = 0, with v[0] = 0 (the centre)")
    if np.any(m_zone <= 0.0) or np.any(u <= 0.0):
        raise ValueError("zone masses and internal energies must be positive")
    if t_out.ndim != 1 or t_out.size < 2 or np.any(np.diff(t_out) <= 0.0):
        raise ValueError("t_out must be at least two increasing times")
    if not (gamma > 1.0 and G >= 0.0 and cfl > 0.0 and c_quad >= 0.0 and c_lin >= 0.0):
        raise ValueError(f"need gamma > 1, G >= 0, cfl > 0, c_quad >= 0, c_lin >= 0; got "
                         f"{gamma}, {G}, {cfl}, {c_quad}, {c_lin}")
    energies = np.zeros((t_out.size, 4))
    radii = np.zeros((t_out.size if keep_radii else 0, n + 1))
    extrema = np.zeros(7)
    start = time.perf_counter()
    steps, status = _integrate(r, v, u, m_zone, t_out, float(gamma), float(G), float(c_quad),
                               float(c_lin), float(cfl), int(max_steps), energies, radii,
                               extrema)
    wall = time.perf_counter() - start
    if status:
        why = "max_steps reached" if status == 1 else "the time step collapsed"
        raise RuntimeError(f"stopped after {steps} steps: {why}")
    out = {"time": t_out, **{k: energies[:, i] for i, k in enumerate(ENERGIES)},
           "peaks": {"E_th_max": extrema[0], "t_E_th_max": extrema[1],
                     "E_kin_max": extrema[2], "t_E_kin_max": extrema[3],
                     "E_pot_min": extrema[4], "t_E_pot_min": extrema[5]},
           "max_rel_energy_error": extrema[6] / abs(energies[0, 3]),
           "steps": int(steps), "wall_s": wall, "r": r, "v": v, "u": u}
    if keep_radii:
        out["radii"] = radii
    return out


def evrard_initial(n_shells=2000, u0=0.05):
    """Interface radii, zone masses and energies of Evrard's sphere in equal-mass shells.

    M(<r) = r^2 (rho = 1/(2 pi r), Evrard 1988), so interface k sits at sqrt(k / N).
    """
    if int(n_shells) != n_shells or n_shells < 2:
        raise ValueError(f"n_shells must be an integer >= 2, got {n_shells!r}")
    n = int(n_shells)
    return np.sqrt(np.arange(n + 1) / n), np.full(n, 1.0 / n), np.full(n, float(u0))


def evrard(n_shells=2000, t_end=3.0, n_out=601, **options):
    """The Evrard collapse in ``n_shells`` shells, energies at ``n_out`` times to ``t_end``.

    ``options`` go to :func:`run`.
    """
    r, m, u = evrard_initial(n_shells)
    return run(r, m, u, np.linspace(0.0, t_end, n_out), **options)


def load_reference(path=None):
    """The finest run of docs/benchmarks/evrard_reference.json (or ``path``).

    Returns a dict of arrays ``time``, ``E_th``, ``E_kin``, ``E_pot``, ``E_tot`` (the keys of
    benchmarks/evrard.py's results), with ``n_shells`` and ``peaks``.
    """
    data = json.loads(Path(JSON if path is None else path).read_text())
    best = max(data["runs"], key=lambda res: res["n_shells"])
    return {"time": np.array(data["time"]), **{k: np.array(best[k]) for k in ENERGIES},
            "n_shells": best["n_shells"], "peaks": best["peaks"]}


def plot(data, path):
    """The four energies of every shell count, and their differences from the finest."""
    from gsph.plotting import _finish, _pyplot
    plt = _pyplot(path)
    from matplotlib.lines import Line2D  # matplotlib is there once _pyplot returned
    runs = sorted(data["runs"], key=lambda res: res["n_shells"])
    t = np.array(data["time"])
    fig, (top, low) = plt.subplots(2, 1, figsize=(7.5, 7), sharex=True,
                                   gridspec_kw={"height_ratios": [2, 1]})
    colours = dict(zip(ENERGIES, ("C3", "C0", "C2", "k")))
    styles = [("--", "-.", ":")[i % 3] for i in range(len(runs) - 1)] + ["-"]
    for res, ls in zip(runs, styles):
        for key in ENERGIES:
            top.plot(t, res[key], ls=ls, color=colours[key], lw=1.3)
            if key != "E_tot" and res is not runs[-1]:
                low.plot(t, np.array(res[key]) - np.array(runs[-1][key]), ls=ls,
                         color=colours[key], lw=1.1)
    drift = max(res["max_rel_energy_error"] for res in runs)
    top.set(ylabel="energy", title="Evrard collapse, 1D Lagrangian reference "
            f"(max |E_tot/E_0 - 1| = {drift:.1e})")
    top.legend([Line2D([], [], color=c) for c in colours.values()], list(colours),
               loc="upper right")
    low.set(xlabel="t", ylabel=f"E - E(N = {runs[-1]['n_shells']})")
    low.legend([Line2D([], [], color="0.3", ls=ls) for ls in styles],
               [f"N = {res['n_shells']}" for res in runs], ncol=len(runs), fontsize=8)
    for ax in (top, low):
        ax.grid(alpha=0.3)
    _finish(fig, plt, path)


def peak_differences(res, ref):
    """Relative differences of the peak energies of ``res`` from ``ref``, and of their times."""
    return {**{k: res["peaks"][k] / ref["peaks"][k] - 1.0
               for k in ("E_th_max", "E_kin_max", "E_pot_min")},
            **{k: res["peaks"][k] - ref["peaks"][k]
               for k in ("t_E_th_max", "t_E_kin_max", "t_E_pot_min")}}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shells", type=int, nargs="+", default=[2000])
    parser.add_argument("--t-end", type=float, default=3.0)
    parser.add_argument("--n-out", type=int, default=601)
    parser.add_argument("--cfl", type=float, default=0.25)
    parser.add_argument("--c-quad", type=float, default=1.0)
    parser.add_argument("--c-lin", type=float, default=1.0)
    parser.add_argument("--cfl-check", action="store_true",
                        help="rerun the smallest shell count with half the time step")
    parser.add_argument("-o", "--output", type=Path, default=JSON)
    parser.add_argument("--plot", action="store_true",
                        help="only redraw the figure from the JSON file")
    args = parser.parse_args(argv)
    if args.plot:
        plot(json.loads(args.output.read_text()), args.output.with_suffix(".png"))
        return
    options = dict(cfl=args.cfl, c_quad=args.c_quad, c_lin=args.c_lin)
    data = {"problem": "Evrard (1988): M = R = G = 1, rho = 1/(2 pi r), u = 0.05, "
                       "gamma = 5/3; 1D spherical Lagrangian, benchmarks/evrard_reference.py",
            "options": dict(options, t_end=args.t_end, gamma=5.0 / 3.0, u0=0.05),
            "time": np.linspace(0.0, args.t_end, args.n_out).tolist(), "runs": []}

    def record(res, n, cfl):
        row = {"n_shells": n, "cfl": cfl, "steps": res["steps"], "wall_s": res["wall_s"],
               "max_rel_energy_error": res["max_rel_energy_error"], "peaks": res["peaks"]}
        print(row, flush=True)
        return row, {k: res[k].tolist() for k in ENERGIES}

    for n in sorted(args.shells):
        row, curves = record(evrard(n, args.t_end, args.n_out, **options), n, args.cfl)
        data["runs"].append({**row, **curves})
    if args.cfl_check:  # the smallest shell count again, half the time step
        res = evrard(data["runs"][0]["n_shells"], args.t_end, args.n_out,
                     **dict(options, cfl=0.5 * args.cfl))
        data["cfl_check"] = record(res, data["runs"][0]["n_shells"], 0.5 * args.cfl)[0]
        data["cfl_check"]["vs_full_step"] = peak_differences(data["cfl_check"], data["runs"][0])
    data["convergence"] = {str(res["n_shells"]): peak_differences(res, data["runs"][-1])
                           for res in data["runs"][:-1]}
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(data, indent=1) + "\n")
    plot(data, args.output.with_suffix(".png"))
    print(json.dumps({k: data.get(k) for k in ("convergence", "cfl_check")}, indent=1))


if __name__ == "__main__":
    main()
