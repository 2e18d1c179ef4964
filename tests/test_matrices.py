"""Structural and aerodynamic matrices against thin-airfoil theory and the paper's equations."""

from __future__ import annotations

import itertools

import jax
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxflutter as jf
from jaxflutter.models.matrices import chebyshev_loads, hysteretic_damping_matrix, load_transform

ALL_DOFS = [",".join(c) for n in (1, 2, 3) for c in itertools.combinations(jf.DOF_NAMES, n)]


def test_thin_plate_mass_matrix_values():
    """Thin homogeneous plate (Sec. 2): x_alpha = -a, r_alpha^2 = 1/3 + a^2, r_delta^2 = 4/45."""
    s = jf.thin_plate_section(0.3, 0.1, 0.7, 0.5)
    m = np.asarray(jf.mass_matrix(s))
    np.testing.assert_allclose(m, [[1, -0.3, 0], [-0.3, 1 / 3 + 0.09, 0], [0, 0, 4 / 45]])


def test_uniform_plate_inertia_by_quadrature():
    """The mass matrix equals int h_i h_j dm for a uniform plate, by Gauss quadrature."""
    a = -0.35
    x, w = np.polynomial.legendre.leggauss(12)
    shapes = np.stack([np.ones_like(x), x - a, x**2 - 1 / 3])
    expected = (shapes * w) @ shapes.T / 2.0  # mass per unit m: int dx / 2
    s = jf.thin_plate_section(a, 0.1, 1.0, 1.0)
    np.testing.assert_allclose(np.asarray(jf.mass_matrix(s)), expected, atol=1e-14)


def test_stiffness_is_plunge_spring_energy():
    """K from the strain energy K_z (zeta + Psi(ab) delta)^2/2 + ... (MODEL.md, symmetric Eq. 3)."""
    a, wz, wd = 0.2, 0.8, 1.3
    s = jf.thin_plate_section(a, 0.1, wz, wd)
    psi = a * a - 1 / 3
    u = np.array([1.0, 0.0, psi])
    expected = wz**2 * np.outer(u, u) + np.diag([0.0, 1 / 3 + a * a, 4 / 45 * wd**2])
    np.testing.assert_allclose(np.asarray(jf.stiffness_matrix(s)), expected, atol=1e-15)


@pytest.mark.parametrize("dofs", ALL_DOFS)
def test_apparent_mass_is_symmetric(dofs):
    """Non-circulatory (apparent) mass of potential flow is symmetric (MODEL.md)."""
    s = jf.thin_plate_section(-0.4, 0.3, 0.9, 1.1, dofs=dofs)
    m = np.asarray(jf.aero_matrices(s).apparent_mass)
    np.testing.assert_allclose(m, m.T, atol=1e-15)


def test_apparent_mass_values():
    """Theodorsen's apparent mass: pi rho b^2 (h'' - b a alpha''), pi rho b^4 (1/8 + a^2) alpha'',
    and the camber term kappa/36 of Eq. (15)."""
    a, kappa = -0.3, 0.2
    m = np.asarray(jf.aero_matrices(jf.thin_plate_section(a, kappa, 1.0, 1.0)).apparent_mass)
    assert m[0, 0] == pytest.approx(kappa)
    assert m[0, 1] == pytest.approx(-a * kappa)
    assert m[1, 1] == pytest.approx(kappa * (1 / 8 + a * a))
    assert m[2, 2] == pytest.approx(kappa / 36)


def _steady_loads(q, a=0.0):
    """Chebyshev loads l_n per (pi rho V^2 b) for steady deformation q (U = 1, C(0) = 1)."""
    loads = chebyshev_loads(a)
    w = np.asarray(loads.downwash_displacement) @ q
    return -np.asarray(loads.stiffness) @ q + np.asarray(loads.circulation) * w


def test_steady_lift_slope_and_camber_lift():
    """Steady thin-airfoil theory: lift 2 pi rho V^2 b (alpha + delta/b) (MODEL.md)."""
    for q, expected in [
        ((0, 1, 0), 2 * np.pi),
        ((0, 0, 1), 2 * np.pi),
        ((0, 0.3, 0.5), 1.6 * np.pi),
    ]:
        lift = -np.pi * _steady_loads(np.array(q, float))[0]  # L = -L0, l per pi rho V^2 b
        assert lift == pytest.approx(expected, rel=1e-14)


def test_steady_camber_has_no_midchord_moment():
    """A parabolic camber line has zero steady moment about mid-chord (thin-airfoil theory)."""
    l0, l1, _ = _steady_loads(np.array([0.0, 0.0, 1.0]))
    assert l1 == pytest.approx(0.0, abs=1e-15)
    # ... and the flat plate's moment about mid-chord is lift times b/2 (lift at quarter chord).
    l0, l1, _ = _steady_loads(np.array([0.0, 1.0, 0.0]))
    assert l1 == pytest.approx(-l0 / 2)


def test_quasi_steady_downwash_is_glauert_integral():
    """alpha_qs + delta_qs (Eq. 9-10) is (1/pi) int w sqrt((1+x)/(1-x)) dx (Glauert weighting),
    computed here by Gauss-Jacobi quadrature of w = V dh/dx + dh/dt for each mode."""
    import scipy.special

    x, wts = scipy.special.roots_jacobi(30, -0.5, 0.5)  # weight (1-x)^-1/2 (1+x)^1/2
    a = 0.27
    loads = chebyshev_loads(a)
    shape = [np.ones_like(x), x - a, x * x - 1 / 3]
    slope = [np.zeros_like(x), np.ones_like(x), 2 * x]
    for j in range(3):
        rate = wts @ shape[j] / np.pi  # coefficient of q_j' (dh/dt)
        disp = wts @ slope[j] / np.pi  # coefficient of U q_j (V dh/dx)
        assert float(loads.downwash_rate[j]) == pytest.approx(rate, abs=1e-13)
        assert float(loads.downwash_displacement[j]) == pytest.approx(disp, abs=1e-13)


def test_camber_alone_reduces_to_eq15():
    """The camber-only frequency-domain equation is the paper's Eq. (15)."""
    kappa, rd2, wd = 0.3, 4 / 45, 1.0
    s = jf.thin_plate_section(0.0, kappa, dofs="camber")
    for k, u, c in [(0.5, 0.8, 0.6 - 0.15j), (1.2, 0.3, 0.55 - 0.1j)]:
        omega = k * u
        ours = (
            -(omega**2) * np.asarray(jf.mass_matrix(s))[0, 0]
            + np.asarray(jf.stiffness_matrix(s))[0, 0]
            - u * u * np.asarray(jf.frequency_domain_aero(s, k, c))[0, 0]
        ) / rd2
        eq15 = (
            -(omega**2) * (1 + kappa / (36 * rd2))
            + 1j * omega * kappa / (18 * rd2) * u * c
            + wd**2
            - kappa / rd2 * (0.5 - c / 3) * u * u
        )
        assert ours == pytest.approx(eq15, rel=1e-14)


def test_spielberg_map_eq13_deflections():
    """Eq. (13): with zeta_S = zeta + 2 delta/3, alpha_S = alpha, delta_S = -delta (a = 0)
    Spielberg's deflection (Eq. 12) equals ours (Eq. 1) at every chord point."""
    x = np.linspace(-1, 1, 7)
    zeta, alpha, delta = 0.3, -0.2, 0.5
    ours = zeta + x * alpha + (x * x - 1 / 3) * delta
    spielberg = (zeta + 2 * delta / 3) + x * alpha + (1 - x * x) * (-delta)
    np.testing.assert_allclose(ours, spielberg, atol=1e-15)


def test_eq14_generalised_force_from_chebyshev_loads():
    """Eq. (14)'s integral N = -int Delta P (1 - x^2) dx evaluated through Eq. (7)'s Chebyshev
    loads: 1 - xi^2 = (T0 - T2)/2 gives N = (L0 - L2)/2 with L_n = -int T_n Delta P dx.
    The paper prints (L2 - L0)/2, the opposite sign (Spielberg's sign for N); our transform of
    Eq. (11) must agree with the integral: N = (2/3) Q_zeta - Q_delta."""
    import scipy.special

    x, w = scipy.special.roots_legendre(8)
    pressure = 0.3 + 0.7 * x - 1.1 * x**2 + 0.4 * x**3  # any smooth Delta P (b = 1)
    cheb = [-(w @ (scipy.special.eval_chebyt(n, x) * pressure)) for n in range(3)]
    n_direct = -(w @ (pressure * (1 - x * x)))
    assert n_direct == pytest.approx((cheb[0] - cheb[2]) / 2, rel=1e-13)
    q = np.asarray(load_transform(0.0)) @ np.array(cheb)
    assert (2 / 3) * q[0] - q[2] == pytest.approx(n_direct, rel=1e-13)
    bimoment = -(w @ (pressure * (x * x - 1 / 3)))
    assert q[2] == pytest.approx(bimoment, rel=1e-13)  # Eq. (11)
    assert q[0] == pytest.approx(-(w @ pressure), rel=1e-13)  # L = -L0


def test_hysteretic_damping_equal_g_is_gK():
    s = jf.thin_plate_section(0.1, 0.2, 0.8, 0.4, structural_damping=0.005)
    np.testing.assert_allclose(
        np.asarray(hysteretic_damping_matrix(s)),
        0.005 * np.asarray(jf.stiffness_matrix(s)),
        atol=1e-16,
    )


@settings(max_examples=40, deadline=None)
@given(
    a=st.floats(-0.95, 0.95),
    kappa=st.floats(1e-3, 2.0),
    wz=st.floats(0.01, 5.0),
    wd=st.floats(0.01, 5.0),
    k=st.floats(1e-3, 10.0),
    dofs=st.sampled_from(ALL_DOFS),
)
def test_matrices_finite_and_symmetric(a, kappa, wz, wd, k, dofs):
    """Property: for any valid section, matrices are finite; M, K, apparent mass symmetric."""
    s = jf.thin_plate_section(a, kappa, wz, wd, dofs=dofs)
    n = len(s.dofs)
    for mat in (jf.mass_matrix(s), jf.stiffness_matrix(s), jf.aero_matrices(s).apparent_mass):
        m = np.asarray(mat)
        assert m.shape == (n, n) and np.all(np.isfinite(m))
        np.testing.assert_allclose(m, m.T, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(np.asarray(jf.mass_matrix(s))) > 0)
    q = np.asarray(jf.frequency_domain_aero(s, k, 0.7 - 0.1j))
    assert q.shape == (n, n) and np.all(np.isfinite(q))


def test_vmapped_assembly_equals_loop(rng):
    a = rng.uniform(-0.8, 0.8, 16)
    kappa = rng.uniform(0.01, 1.0, 16)
    wz, wd = rng.uniform(0.1, 3, 16), rng.uniform(0.1, 3, 16)
    batch = jf.thin_plate_section(a, kappa, wz, wd).broadcast()
    stacked = jax.vmap(jf.frequency_domain_aero, in_axes=(0, None, None))(batch, 0.4, 0.8 - 0.1j)
    for i in range(16):
        one = jf.thin_plate_section(a[i], kappa[i], wz[i], wd[i])
        np.testing.assert_allclose(
            np.asarray(stacked[i]),
            np.asarray(jf.frequency_domain_aero(one, 0.4, 0.8 - 0.1j)),
            rtol=1e-14,
            atol=1e-15,
        )


def _spd_pair(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    mass = a @ a.T + n * np.eye(n)
    b = rng.normal(size=(n, n))
    stiffness = b @ np.diag(np.logspace(-1, 3, n)) @ b.T + 1e-2 * np.eye(n)
    return mass, stiffness


def test_equivalent_viscous_damping_is_g_omega_in_every_mode():
    """phi_i^T D phi_j = g omega_i delta_ij over SciPy's mass-normalised modes of (M, K)."""
    from jaxflutter.models.matrices import equivalent_viscous_damping

    mass, stiffness = _spd_pair(12, 0)
    g = 0.03
    damping = np.asarray(equivalent_viscous_damping(np.full(12, g), mass, stiffness))
    eigenvalues, modes = scipy.linalg.eigh(stiffness, mass)
    modal = modes.T @ damping @ modes
    omega = np.sqrt(eigenvalues)
    np.testing.assert_allclose(modal, np.diag(g * omega), atol=1e-11 * g * omega.max())
    # The square root itself: D = g M (M^-1 K)^(1/2), against SciPy's sqrtm.
    root = scipy.linalg.sqrtm(np.linalg.solve(mass, stiffness)).real
    np.testing.assert_allclose(damping, g * mass @ root, rtol=1e-9, atol=1e-12)


def test_equivalent_viscous_damping_differentiable_at_degenerate_modes():
    """K = s M: all modes degenerate, D = g sqrt(s) M, so dD/ds = g M / (2 sqrt(s)) (finite)."""
    from jaxflutter.models.matrices import equivalent_viscous_damping

    mass, _ = _spd_pair(8, 1)
    g, s = 0.02, 4.0

    def total(scale):
        return jax.numpy.sum(equivalent_viscous_damping(jax.numpy.full(8, g), mass, scale * mass))

    np.testing.assert_allclose(float(total(s)), g * np.sqrt(s) * mass.sum(), rtol=1e-12)
    np.testing.assert_allclose(float(jax.grad(total)(s)), g * mass.sum() / (2 * np.sqrt(s)),
                               rtol=1e-10)  # fmt: skip
