"""An independent NumPy/SciPy strip-theory flutter solver for a uniform cantilever wing.

Written for the tests and sharing no code with jaxflutter: a Galerkin
discretisation on the uncoupled clamped-free modes (bending:
``cosh - cos - sigma (sinh - sin)`` with ``1 + cos(beta L) cosh(beta L) = 0``;
torsion: ``sin((2j - 1) pi y / 2L)``), Theodorsen's lift and moment in the form
of Bisplinghoff, Ashley and Halfman, *Aeroelasticity* (1955), Eq. (5-310)
(``h`` down, ``alpha`` nose up, about the elastic axis), ``C(k)`` from SciPy's
Hankel functions, and the V-g method: ``K^-1 (M + A(k)) q = Z q``,
``Z = (1 + i g) / omega^2``. Integrals by Gauss-Legendre quadrature.
"""

from __future__ import annotations

import numpy as np
from scipy import optimize, special

#: The Goland wing (Goland 1945, J. Appl. Mech. 12), SI units: the keyword arguments of
#: ``jaxflutter.wing`` (semi-span, semi-chord, elastic axis in semi-chords, mass per span,
#: x_alpha, I_alpha about the elastic axis, EI, GJ).
GOLAND = dict(
    semi_span=6.096,
    semi_chord=0.9144,
    elastic_axis=-0.34,
    mass_per_span=35.71,
    cg_offset=0.2,
    inertia_per_span=8.64,
    bending_stiffness=9.77e6,
    torsion_stiffness=0.987e6,
)


def theodorsen(k):
    h1 = special.hankel2(1, k)
    h0 = special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def _bending_roots(n):
    f = lambda x: 1.0 + np.cos(x) * np.cosh(x)  # noqa: E731
    return np.array(
        [optimize.brentq(f, (i + 0.5) * np.pi - 1.0, (i + 0.5) * np.pi + 1.0) for i in range(n)]
    )


class UniformWing:
    """Galerkin matrices of a uniform wing with ``nb`` bending and ``nt`` torsion modes."""

    def __init__(self, L, b, a, m, x_alpha, I_alpha, EI, GJ, rho, nb=6, nt=6, n_gauss=200):
        self.b, self.a, self.rho = b, a, rho
        y, w = np.polynomial.legendre.leggauss(n_gauss)
        y = 0.5 * L * (y + 1.0)
        w = 0.5 * L * w
        beta = _bending_roots(nb) / L
        phi, phi_dd = [], []
        for bt in beta:
            bl = bt * L
            sig = (np.cosh(bl) + np.cos(bl)) / (np.sinh(bl) + np.sin(bl))
            phi.append(np.cosh(bt * y) - np.cos(bt * y) - sig * (np.sinh(bt * y) - np.sin(bt * y)))
            phi_dd.append(
                bt**2
                * (np.cosh(bt * y) + np.cos(bt * y) - sig * (np.sinh(bt * y) + np.sin(bt * y)))
            )
        lam = (2 * np.arange(1, nt + 1) - 1) * np.pi / (2 * L)
        psi = [np.sin(l * y) for l in lam]
        psi_d = [l * np.cos(l * y) for l in lam]
        Phi = np.array(phi)  # (nb, q)
        Psi = np.array(psi)
        S = m * b * x_alpha
        n = nb + nt
        M = np.zeros((n, n))
        K = np.zeros((n, n))
        M[:nb, :nb] = (Phi * m * w) @ Phi.T
        M[:nb, nb:] = (Phi * S * w) @ Psi.T
        M[nb:, :nb] = M[:nb, nb:].T
        M[nb:, nb:] = (Psi * I_alpha * w) @ Psi.T
        K[:nb, :nb] = (np.array(phi_dd) * EI * w) @ np.array(phi_dd).T
        K[nb:, nb:] = (np.array(psi_d) * GJ * w) @ np.array(psi_d).T
        self.M, self.K = M, K
        self.Hh = (Phi * w) @ Phi.T
        self.Ha = (Phi * w) @ Psi.T
        self.Aa = (Psi * w) @ Psi.T
        self.nb = nb

    def aero(self, k):
        """``A(k)``: the generalised aerodynamic force is ``omega^2 A(k) q`` (per unit h, alpha)."""
        b, a, rho = self.b, self.a, self.rho
        C = theodorsen(k)
        # L / omega^2 and M / omega^2 per unit h (m) and alpha (rad), harmonic motion
        # (V = omega b / k, d/dt = i omega):
        #   L = pi rho b^2 (hdd + V ad - b a add) + 2 pi rho V b C (hd + V alpha + b(1/2 - a) ad)
        V = b / k  # per unit omega
        L_h = np.pi * rho * b**2 * (-1.0) + 2 * np.pi * rho * V * b * C * 1j
        L_a = np.pi * rho * b**2 * (1j * V + b * a) + 2 * np.pi * rho * V * b * C * (
            V + 1j * b * (0.5 - a)
        )
        M_h = np.pi * rho * b**2 * (-b * a) + 2 * np.pi * rho * V * b**2 * (a + 0.5) * C * 1j
        M_a = np.pi * rho * b**2 * (
            -1j * V * b * (0.5 - a) + b**2 * (0.125 + a * a)
        ) + 2 * np.pi * rho * V * b**2 * (a + 0.5) * C * (V + 1j * b * (0.5 - a))
        nb = self.nb
        n = self.M.shape[0]
        A = np.zeros((n, n), complex)
        # generalised forces: -L on h, M on alpha
        A[:nb, :nb] = -L_h * self.Hh
        A[:nb, nb:] = -L_a * self.Ha
        A[nb:, :nb] = M_h * self.Ha.T
        A[nb:, nb:] = M_a * self.Aa
        return A

    def vg(self, k):
        """Speeds (m/s), damping ``g`` and frequencies (rad/s) of every mode at ``k``."""
        Z = np.linalg.eigvals(np.linalg.solve(self.K, self.M + self.aero(k)))
        omega = 1.0 / np.sqrt(Z.real)
        return omega * self.b / k, Z.imag / Z.real, omega

    def natural_frequencies(self):
        from scipy.linalg import eigh

        return np.sqrt(eigh(self.K, self.M, eigvals_only=True))

    def flutter(self, k_high=3.0, k_low=0.05, n=600):
        """Lowest speed where a mode's ``g`` crosses zero upwards (``k`` falling).

        Returns ``(V, omega)``."""
        ks = np.geomspace(k_high, k_low, n)
        Z0 = None
        tracks = []
        for k in ks:
            Z = np.linalg.eigvals(np.linalg.solve(self.K, self.M + self.aero(k)))
            if Z0 is not None:  # nearest-neighbour continuation of each branch
                order = []
                free = list(range(len(Z)))
                for z in Z0:
                    j = min(free, key=lambda i: abs(Z[i] - z))
                    free.remove(j)
                    order.append(j)
                Z = Z[order]
            tracks.append(Z)
            Z0 = Z
        tracks = np.array(tracks)
        g = tracks.imag / tracks.real
        best = (np.inf, np.nan)
        for mode in range(tracks.shape[1]):
            for i in np.nonzero((g[:-1, mode] < 0) & (g[1:, mode] >= 0))[0]:
                z_ref = tracks[i, mode]

                def gk(k, z_ref=z_ref):
                    Z = np.linalg.eigvals(np.linalg.solve(self.K, self.M + self.aero(k)))
                    z = Z[np.argmin(abs(Z - z_ref))]
                    return z.imag / z.real

                k_root = optimize.brentq(gk, ks[i + 1], ks[i], xtol=1e-14, rtol=1e-13)
                Z = np.linalg.eigvals(np.linalg.solve(self.K, self.M + self.aero(k_root)))
                z = Z[np.argmin(abs(Z - z_ref))]
                omega = 1.0 / np.sqrt(z.real)
                speed = omega * self.b / k_root
                if speed < best[0]:
                    best = (speed, omega)
        return best
