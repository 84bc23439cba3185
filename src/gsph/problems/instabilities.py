"""Fluid instabilities: the Kelvin-Helmholtz shear layer of McNally, Lyra & Passy (2012)."""
import numpy as np

from ..boundaries import Box
from ..particles import Particles
from ..scene import Scene

__all__ = ["kelvin_helmholtz", "kh_velocity", "kh_mode_amplitude", "kh_amplitude_history",
           "fit_growth_rate"]

def kh_velocity(y, delta=0.025, v_light=-0.5, v_dense=0.5):
    """Smoothed shear flow of McNally et al. (2012) eq. 1, for the band 0.25 < y < 0.75:

    v_x = U1 - Um exp((y - 1/4)/delta)     (0 <= y < 1/4)
          U2 + Um exp((1/4 - y)/delta)     (1/4 <= y < 1/2)
          U2 + Um exp((y - 3/4)/delta)     (1/2 <= y < 3/4)
          U1 - Um exp((3/4 - y)/delta)     (3/4 <= y < 1)

    with U1 = ``v_light``, U2 = ``v_dense`` and Um = (U1 - U2)/2 (periodic in y, period 1).
    """
    y = np.mod(np.asarray(y, dtype=float), 1.0)
    u1, u2 = v_light, v_dense
    um = 0.5 * (u1 - u2)
    return np.where(y < 0.25, u1 - um * np.exp((y - 0.25) / delta),
                    np.where(y < 0.5, u2 + um * np.exp((0.25 - y) / delta),
                             np.where(y < 0.75, u2 + um * np.exp((y - 0.75) / delta),
                                      u1 - um * np.exp((0.75 - y) / delta))))


def _rows(nx, ny, y0, height):
    x = (np.arange(nx) + 0.5) / nx
    y = y0 + (np.arange(ny) + 0.5) * height / ny
    return np.stack(np.meshgrid(x, y, indexing="ij"), -1).reshape(-1, 2)


def kelvin_helmholtz(n=64, delta=0.025, amplitude=0.01, pressure=2.5, gamma=5.0 / 3.0,
                     t_end=2.0):
    """Kelvin-Helmholtz instability in the periodic box [0, 1]^2 (McNally, Lyra & Passy
    2012, ApJS 201, 18; Price 2008, J. Comput. Phys. 227, 10040).

    A dense band (rho = 2, v_x = +0.5) for 0.25 < y < 0.75 between light layers (rho = 1,
    v_x = -0.5), uniform pressure ``pressure``; the shear is smoothed over ``delta``
    (:func:`kh_velocity`) and seeded with v_y = ``amplitude`` sin(4 pi x) everywhere.

    The particles have equal masses m = 1/n^2: the light layers are a square lattice of
    ``n`` particles per unit length (n multiple of 4), the band one of about sqrt(2) n
    per unit length (nx columns, ny rows with nx ny as close as possible to n^2 and nx/ny
    close to 2), so the density jump is that of the lattices and its width is the kernel's.
    The band's density is 2 nx ny / n^2 (within 2 % of 2 for n >= 16, 0.02 % at n = 64;
    the value is ``scene.reference["rho_dense"]``); u makes the pressure uniform. N is
    about 1.5 n^2 (n = 64: 6143; n = 128: 24 663).
    Mode growth: :func:`kh_mode_amplitude`; the linear rate:
    :func:`gsph.analytic.kh_growth_rate`.
    """
    n = int(n)
    if n < 16 or n % 4:
        raise ValueError(f"n must be a multiple of 4 and at least 16, got {n}")
    if not (delta > 0 and pressure > 0 and gamma > 1):
        raise ValueError("need delta > 0, pressure > 0 and gamma > 1")
    nx2 = int(round(np.sqrt(2.0) * n))
    ny2 = min((max(1, n * n // nx2), n * n // nx2 + 1), key=lambda m: abs(nx2 * m - n * n))
    light = np.concatenate([_rows(n, n // 4, 0.0, 0.25), _rows(n, n // 4, 0.75, 0.25)])
    dense = _rows(nx2, ny2, 0.25, 0.5)
    pos = np.concatenate([light, dense])
    m = 1.0 / n**2
    rho_dense = m * nx2 * ny2 / 0.5
    rho = np.concatenate([np.full(len(light), 1.0), np.full(len(dense), rho_dense)])
    vel = np.zeros_like(pos)
    vel[:, 0] = kh_velocity(pos[:, 1], delta)
    vel[:, 1] = amplitude * np.sin(4.0 * np.pi * pos[:, 0])
    h = np.sqrt(m / rho)
    parts = Particles(pos=pos, vel=vel, mass=m, u=pressure / ((gamma - 1.0) * rho), h=h)
    box = Box([0.0, 0.0], [1.0, 1.0], periodic=True)
    ref = {"kind": "kelvin_helmholtz", "rho_light": 1.0, "rho_dense": rho_dense,
           "v_light": -0.5, "v_dense": 0.5, "delta": delta, "pressure": pressure,
           "gamma": gamma, "k": 4.0 * np.pi, "amplitude": amplitude, "n": n}
    return Scene(parts, box, gamma=gamma, name="kelvin_helmholtz", reference=ref, t_end=t_end)


def kh_mode_amplitude(pos, vel, volume):
    """Amplitude of the sin/cos(4 pi x) mode of v_y at the two interfaces (McNally et al.
    2012 eqs. 4-7, with particle volumes for the integrals):

    s = sum_i V_i v_y,i sin(4 pi x_i) w_i,  c = sum_i V_i v_y,i cos(4 pi x_i) w_i,
    d = sum_i V_i w_i,   M = 2 sqrt((s/d)^2 + (c/d)^2),

    w_i = exp(-4 pi |y_i - 1/4|) for y_i < 1/2 and exp(-4 pi |(1 - y_i) - 1/4|) otherwise.
    ``volume`` is V_i = m_i/rho_i (or h_i^2, McNally's choice for SPH).
    """
    pos = np.asarray(pos, dtype=float)
    vel = np.asarray(vel, dtype=float)
    x, y, vy = pos[:, 0], pos[:, 1], vel[:, 1]
    vol = np.broadcast_to(np.asarray(volume, dtype=float), x.shape)
    w = vol * np.where(y < 0.5, np.exp(-4 * np.pi * np.abs(y - 0.25)),
                       np.exp(-4 * np.pi * np.abs((1.0 - y) - 0.25)))
    s = np.sum(w * vy * np.sin(4 * np.pi * x))
    c = np.sum(w * vy * np.cos(4 * np.pi * x))
    d = np.sum(w)
    return float(2.0 * np.hypot(s / d, c / d))


def kh_amplitude_history(sim, t_end, dt_out):
    """Step ``sim`` to ``t_end``, recording the mode amplitude (:func:`kh_mode_amplitude`,
    volumes m/rho) at the start and at the first step past every multiple of ``dt_out``.

    Returns
    -------
    t, amplitude : ndarray
    """
    t, amp = [], []
    next_out = sim.time
    while True:
        if sim.time >= next_out - 1e-12 or sim.time >= t_end * (1 - 1e-14):
            ds = sim.snapshot()
            t.append(sim.time)
            amp.append(kh_mode_amplitude(ds["x"].values, ds["v"].values,
                                         ds["m"].values / ds["rho"].values))
            while next_out <= sim.time + 1e-12:
                next_out += dt_out
        if sim.time >= t_end * (1 - 1e-14):
            break
        sim.step(min(sim.timestep(), t_end - sim.time))
    return np.array(t), np.array(amp)


def fit_growth_rate(t, amplitude, window):
    """Least-squares (slope, intercept) of ln(amplitude) against t over ``window`` =
    (t0, t1): the exponential growth rate of the linear phase."""
    t = np.asarray(t)
    sel = (t >= window[0]) & (t <= window[1])
    slope, icept = np.polyfit(t[sel], np.log(np.asarray(amplitude)[sel]), 1)
    return float(slope), float(icept)
