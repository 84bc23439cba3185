"""Linear growth rate of the Kelvin-Helmholtz instability of a plane shear layer.

The sharp, incompressible interface (Chandrasekhar 1961, Hydrodynamic and Hydromagnetic
Stability, §101): sigma = k dv sqrt(rho1 rho2)/(rho1 + rho2).

A finite-thickness, compressible layer U(y), rho(y) at uniform pressure P (adiabatic
index gamma): normal modes p(y) exp(i k (x - c t)) of the pressure perturbation obey the
compressible Rayleigh equation (Lees & Lin 1946; Blumen 1970, J. Fluid Mech. 40, 769;
Blumen, Drazin & Billings 1975, J. Fluid Mech. 71, 305)

    d/dy [ p' / (rho W^2) ] = [ k^2 / (rho W^2) - 1/(gamma P) ] p,     W = k (c - U),

solved here by shooting: from the solutions that decay away from the layer in the uniform
gas on either side, p ~ exp(-+kappa y) with kappa^2 = k^2 - W^2 rho/(gamma P) (Re kappa > 0),
integrated (RK4) to the centre of the layer, where p and q = p'/(rho W^2) (proportional to
the normal displacement) must match; c is found by a complex secant iteration. The growth
rate is sigma = k Im c. With zero thickness the matching condition is the compressible
vortex-sheet relation rho1 W1^2 / kappa1 + rho2 W2^2 / kappa2 = 0 (Landau & Lifshitz,
Fluid Mechanics §84; Miles 1958, J. Fluid Mech. 4, 538).
"""
import numpy as np

__all__ = ["kh_sharp_growth_rate", "shear_layer_phase_speed", "kh_growth_rate"]


def kh_sharp_growth_rate(k, dv, rho1, rho2):
    """Incompressible vortex sheet: sigma = k dv sqrt(rho1 rho2) / (rho1 + rho2)
    (Chandrasekhar 1961 §101).

    >>> round(kh_sharp_growth_rate(4 * np.pi, 1.0, 1.0, 2.0), 3)
    5.924
    """
    return float(k * abs(dv) * np.sqrt(rho1 * rho2) / (rho1 + rho2))


def _match(c, k, y_lo, y_hi, u_lo, r_lo, u_hi, r_hi, inv_gp):
    """Mismatch q/p (lower solution) - q/p (upper solution) at y = 0 for phase speed c.

    ``y_lo`` runs from -L up to 0 and ``y_hi`` from +L down to 0; ``u_*``, ``r_*`` hold U
    and rho at the nodes and half-nodes (2 m + 1 values for m steps)."""
    out = []
    for y, u, r, sign in ((y_lo, u_lo, r_lo, 1.0), (y_hi, u_hi, r_hi, -1.0)):
        w0 = k * (c - u[0])
        kap = np.sqrt(k * k - w0 * w0 * r[0] * inv_gp + 0j)
        p, q = 1.0 + 0j, sign * kap / (r[0] * w0 * w0)   # p ~ exp(-+kappa y): decays outward
        step = (y[-1] - y[0]) / (len(y) - 1)
        w = k * (c - u)
        a = r * w * w                                  # p' = a q
        b = k * k / a - inv_gp                         # q' = b p
        for j in range(len(y) - 1):
            a0, a1, a2 = a[2 * j], a[2 * j + 1], a[2 * j + 2]
            b0, b1, b2 = b[2 * j], b[2 * j + 1], b[2 * j + 2]
            k1p, k1q = a0 * q, b0 * p
            k2p, k2q = a1 * (q + 0.5 * step * k1q), b1 * (p + 0.5 * step * k1p)
            k3p, k3q = a1 * (q + 0.5 * step * k2q), b1 * (p + 0.5 * step * k2p)
            k4p, k4q = a2 * (q + step * k3q), b2 * (p + step * k3p)
            p, q = (p + step / 6 * (k1p + 2 * k2p + 2 * k3p + k4p),
                    q + step / 6 * (k1q + 2 * k2q + 2 * k3q + k4q))
            s = abs(p)
            p, q = p / s, q / s
        out.append(q / p)
    return out[0] - out[1]


def shear_layer_phase_speed(k, velocity, density, half_width, gamma_p=np.inf,
                            c_guess=None, steps=400, tol=1e-11, max_iter=60):
    """Complex phase speed c of the unstable normal mode exp(i k (x - c t)) of the shear
    layer U = ``velocity(y)``, rho = ``density(y)`` centred on y = 0 (uniform outside
    |y| > ``half_width``), at uniform pressure with gamma P = ``gamma_p`` (inf:
    incompressible). Solves the compressible Rayleigh equation of the module docstring
    by shooting with ``steps`` RK4 steps per side. Growth rate: k Im c.

    ``density`` may jump at y = 0: each side is evaluated from its own side.
    ``c_guess`` defaults to the incompressible vortex-sheet root. Checked against
    Michalke (1964) and the compressible vortex sheet (tests/hard/test_kelvin_helmholtz.py).
    """
    k = float(k)
    inv_gp = 0.0 if not np.isfinite(gamma_p) else 1.0 / float(gamma_p)
    L = float(half_width)
    eps = 1e-12 * max(L, 1.0)
    nodes = np.linspace(0.0, 1.0, 2 * steps + 1)
    y_lo = -L * (1.0 - nodes[::2])
    y_hi = L * (1.0 - nodes[::2])
    yl = -L * (1.0 - nodes) - eps
    yh = L * (1.0 - nodes) + eps
    u_lo, r_lo = np.asarray(velocity(yl), float), np.asarray(density(yl), float)
    u_hi, r_hi = np.asarray(velocity(yh), float), np.asarray(density(yh), float)
    if c_guess is None:
        r1, r2, u1, u2 = r_lo[0], r_hi[0], u_lo[0], u_hi[0]
        c_guess = ((r1 * u1 + r2 * u2) + 1j * np.sqrt(r1 * r2) * abs(u2 - u1)) / (r1 + r2)
    args = (k, y_lo, y_hi, u_lo, r_lo, u_hi, r_hi, inv_gp)
    c0, c1 = complex(c_guess), complex(c_guess) * (1 + 1e-3) + 1e-4j
    f0, f1 = _match(c0, *args), _match(c1, *args)
    for _ in range(max_iter):
        if f1 == f0:
            break
        c2 = c1 - f1 * (c1 - c0) / (f1 - f0)
        c0, f0 = c1, f1
        c1, f1 = c2, _match(c2, *args)
        if abs(c1 - c0) < tol * max(abs(c1), 1e-30):
            if not c1.imag > 0:
                raise RuntimeError(f"the iteration found a non-growing mode c = {c1}; "
                                   "try another c_guess")
            return c1
    raise RuntimeError(f"the shear-layer eigenvalue did not converge (last c = {c1})")


def kh_growth_rate(delta=0.025, rho_light=1.0, rho_dense=2.0, v_light=-0.5, v_dense=0.5,
                   pressure=2.5, gamma=5.0 / 3.0, k=4 * np.pi, density="step", steps=400):
    """Linear growth rate sigma = k Im c of one interface of the Kelvin-Helmholtz scene
    (:func:`gsph.problems.kelvin_helmholtz`): velocity ramp of McNally et al. (2012) eq. 1
    (:func:`gsph.problems.instabilities.kh_velocity`, width ``delta``, about one
    interface), compressible
    (gamma P = ``gamma * pressure``; ``pressure=np.inf`` for the incompressible rate).

    ``density="step"``: rho jumps at the interface (the scene's two lattices);
    ``"smooth"``: McNally's density ramp rho = rho1 - rho_m exp((y - 1/4)/delta) ...
    with the same form as the velocity. The interfaces are 1/2 apart, so their coupling
    changes sigma by O(exp(-k/2)) = 0.2 % at k = 4 pi and is left out. delta = 0 gives
    the compressible vortex sheet.
    """
    if density not in ("step", "smooth"):
        raise ValueError(f"density must be 'step' or 'smooth', got {density!r}")

    def ramp(y, a1, a2, d):              # McNally eq. 1 about one interface (y = 0)
        y = np.asarray(y, dtype=float)
        if d == 0:
            return np.where(y < 0, a1, a2)
        am = 0.5 * (a1 - a2)
        return np.where(y < 0, a1 - am * np.exp(np.minimum(y, 0) / d),
                        a2 + am * np.exp(-np.maximum(y, 0) / d))

    def solve(d, guess):
        return shear_layer_phase_speed(
            k, lambda y: ramp(y, v_light, v_dense, d),
            lambda y: ramp(y, rho_light, rho_dense, d if density == "smooth" else 0.0),
            20.0 * d, gamma_p=gamma * pressure, c_guess=guess, steps=steps if d > 0 else 1)

    c = None
    if delta > 0:                        # continuation from a thin layer, k d = 0.01
        for d in np.geomspace(min(delta, 0.01 / k), delta,
                              1 + int(np.ceil(4 * np.log10(max(delta * k / 0.01, 1.0))))):
            c = solve(d, c)
    else:
        c = solve(0.0, None)
    return float(k * c.imag)
