"""State-space assembly and eigenvalues against closed forms and independent references."""

from __future__ import annotations

import jax
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import jaxflutter as jf
from jaxflutter.aero.lags import FIT8
from jaxflutter.solve.statespace import (
    QUASI_STEADY,
    eigenvalues,
    max_growth_rate,
    state_matrix,
    state_matrix_coefficients,
)

from .conftest import camber_alone_reference, slow_except


def test_no_flow_eigenvalues_are_structural_frequencies():
    """At U -> 0 the state-space eigenvalues are the in-vacuo modes of (M + M_a, K),
    computed independently by SciPy's generalised symmetric eigensolver."""
    s = jf.thin_plate_section(0.1, 0.2, 0.7, 1.3)
    mass = np.asarray(jf.mass_matrix(s) + jf.aero_matrices(s).apparent_mass)
    omega2 = scipy.linalg.eigh(np.asarray(jf.stiffness_matrix(s)), mass, eigvals_only=True)
    values = np.asarray(eigenvalues(s, 1e-9, jf.JONES))
    oscillatory = np.sort(values.imag[values.imag > 1e-6])
    np.testing.assert_allclose(oscillatory, np.sqrt(omega2), rtol=1e-7)


def test_lag_states_reproduce_approximate_theodorsen():
    """For harmonic motion, eliminating the lag states gives C_approx(k): the state matrix's
    characteristic equation at p = i omega equals det(-omega^2 M + K - U^2 Q_approx(k))."""
    s = jf.thin_plate_section(0.0, 0.2, 1.0, 0.5)
    u = 0.8
    matrix = np.asarray(state_matrix(s, u, jf.JONES))
    for lam in np.linalg.eigvals(matrix)[:3]:
        k = lam / (1j * u)  # complex reduced frequency p b / (i V)
        c = complex(jf.theodorsen_approx(jf.JONES, k))
        q = np.asarray(jf.frequency_domain_aero(s, k, c))
        m, kk = np.asarray(jf.mass_matrix(s)), np.asarray(jf.stiffness_matrix(s))
        flutter_matrix = lam**2 * m + kk - u * u * q
        assert abs(np.linalg.det(flutter_matrix)) < 1e-10 * np.linalg.norm(flutter_matrix) ** 3


def test_coefficients_equal_direct_assembly(rng):
    s = jf.thin_plate_section(-0.2, 0.3, 0.6, 0.9, structural_damping=0.01)
    coefficients = state_matrix_coefficients(s, FIT8)
    for u in rng.uniform(0.01, 3.0, 4):
        direct = np.asarray(state_matrix(s, u, FIT8))
        np.testing.assert_allclose(np.asarray(coefficients.at(u)), direct, rtol=1e-13, atol=1e-13)


def _camber_crossing(kappa, lags):
    s = jf.thin_plate_section(0.0, kappa, dofs="camber")
    lo, hi = 0.2, 1.5
    assert max_growth_rate(s, lo, lags) < 0 < max_growth_rate(s, hi, lags)
    return scipy.optimize.brentq(lambda u: float(max_growth_rate(s, u, lags)), lo, hi, xtol=1e-13)


@pytest.mark.parametrize("kappa", slow_except({0.2, 1.0}, [0.05, 0.2, 0.5, 1.0]))
def test_camber_alone_crossing_matches_eq17(kappa):
    """Eq. (16)-(18): the state space with the high-order fit crosses zero at V_F* within 1e-3,
    with R. T. Jones's approximation within 1 %."""
    _, _, v_f = camber_alone_reference(kappa)
    assert _camber_crossing(kappa, FIT8) == pytest.approx(v_f, rel=1e-3)
    assert _camber_crossing(kappa, jf.JONES) == pytest.approx(v_f, rel=1e-2)


def test_eq18_coefficient():
    """The paper quotes V_F* ~ (1.14 + 3.91 kappa)^(-1/2): k_F^2 ~ 1.14 and c ~ 3.91."""
    k_f, c, _ = camber_alone_reference(0.1)
    assert k_f == pytest.approx(1.070, abs=5e-4)
    assert c == pytest.approx(3.91, abs=0.01)
    assert k_f**2 == pytest.approx(1.14, abs=0.01)


@pytest.mark.parametrize("kappa", [0.01, 0.2, 2.0])
def test_quasi_steady_camber_alone_never_unstable(kappa):
    """Sec. 4.1: without the wake, camber alone does not flutter (it only diverges, at V_D*)."""
    s = jf.thin_plate_section(0.0, kappa, dofs="camber")
    v_d = np.sqrt(6 * (4 / 45) / kappa)
    speeds = np.linspace(1e-3, 0.999 * v_d, 300)
    growth = jax.vmap(lambda u: max_growth_rate(s, u, QUASI_STEADY))(speeds)
    assert np.all(np.asarray(growth) <= 1e-12)
    assert float(max_growth_rate(s, 1.001 * v_d, QUASI_STEADY)) > 0  # divergence beyond V_D*


def test_batched_eigenvalues_equal_loop(rng):
    a = rng.uniform(-0.5, 0.5, 6)
    wd = rng.uniform(0.1, 2.0, 6)
    speeds = rng.uniform(0.1, 2.0, 6)
    batch = jf.thin_plate_section(a, 0.2, 1.0, wd).broadcast()
    stacked = np.asarray(jax.vmap(lambda s, u: eigenvalues(s, u, FIT8))(batch, speeds))
    for i in range(6):
        one = jf.thin_plate_section(a[i], 0.2, 1.0, wd[i])
        expected = np.sort_complex(
            np.linalg.eigvals(np.asarray(state_matrix(one, speeds[i], FIT8)))
        )
        np.testing.assert_allclose(np.sort_complex(stacked[i]), expected, rtol=1e-10, atol=1e-12)
