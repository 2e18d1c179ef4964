"""Characteristic polynomial and Routh-Hurwitz test, against NumPy's eigenvalues."""

from __future__ import annotations

import itertools

import jax.numpy as jnp
import numpy as np
import pytest

import jaxflutter as jf
from jaxflutter.solve.characteristic import (
    characteristic_polynomial,
    coefficients_at,
    hurwitz_determinant,
    hurwitz_screen,
    routh_stable,
)
from jaxflutter.solve.statespace import QUASI_STEADY, state_matrix_coefficients

from .conftest import slow_except

DOF_SETS = ["plunge,pitch,camber", "plunge,pitch", "plunge,camber", "pitch,camber", "camber"]
WAKES = {"jones": jf.JONES, "fit": jf.FIT8, "quasi-steady": QUASI_STEADY}


def random_sections(seed: int, n: int, dofs: str):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield jf.thin_plate_section(
            rng.uniform(-0.4, 0.4),
            rng.uniform(0.02, 0.5),
            rng.uniform(0.02, 3.0),
            rng.uniform(0.02, 3.0),
            dofs=dofs,
            structural_damping=float(rng.choice([0.0, 0.005])),
        )


@pytest.mark.slow
@pytest.mark.parametrize("dofs, wake", list(itertools.product(DOF_SETS, WAKES)))
def test_roots_are_the_eigenvalues_over_speed(dofs, wake):
    """chi(., U) is the characteristic polynomial of A(U) / U (np.poly of NumPy's eigvals)."""
    lags = WAKES[wake]
    for section in random_sections(0, 3, dofs):
        coefficients = state_matrix_coefficients(section, lags)
        chi = characteristic_polynomial(coefficients, section.n_dof, lags.poles)
        for speed in (0.3, 1.7, 4.0):
            expected = np.poly(np.linalg.eigvals(np.asarray(coefficients.at(speed))) / speed)
            ours = np.asarray(coefficients_at(chi, speed))[::-1]
            np.testing.assert_allclose(
                ours / ours[0], expected, rtol=1e-9, atol=1e-11 * np.max(np.abs(expected))
            )


#: The default tier's Routh cases: one per dof set, the wakes and the array forms in turn
#: (so each wake and both forms run); the slow tier runs every combination.
_FAST_ROUTH = {(dofs, list(WAKES)[i % 3], bool(i % 2)) for i, dofs in enumerate(DOF_SETS)}


@pytest.mark.parametrize(
    "dofs, wake, rolled",
    slow_except(
        _FAST_ROUTH,
        itertools.product(DOF_SETS, WAKES, [False, True]),
        id=lambda dofs, wake, rolled: f"{dofs}-{wake}-{'rolled' if rolled else 'unrolled'}",
    ),
)
def test_routh_test_agrees_with_eigenvalues(dofs, wake, rolled):
    """Routh-Hurwitz says stable exactly where NumPy's max Re(eig) < tol (away from |g| < 1e-9),
    with the array written out and rolled into a loop."""
    lags, tol = WAKES[wake], 1e-10
    speeds = np.linspace(0.005, 5.0, 200)
    for section in random_sections(1, 4, dofs):
        coefficients = state_matrix_coefficients(section, lags)
        chi = characteristic_polynomial(coefficients, section.n_dof, lags.poles)
        stable = np.asarray(routh_stable(chi, jnp.asarray(speeds), tol, rolled))
        growth = np.array(
            [np.linalg.eigvals(np.asarray(coefficients.at(u))).real.max() for u in speeds]
        )
        decided = np.abs(growth - tol) > 1e-9
        np.testing.assert_array_equal(stable[decided], (growth < tol)[decided])


@pytest.mark.parametrize("rolled", [False, True], ids=["unrolled", "rolled"])
def test_routh_test_is_never_stable_on_nan(rolled):
    """Non-finite coefficients never pass as stable."""
    chi = jnp.full((5, 3), jnp.nan)
    assert not bool(routh_stable(chi, 1.0, 1e-10, rolled))


@pytest.mark.parametrize("rolled", [False, True], ids=["unrolled", "rolled"])
def test_routh_test_on_closed_form_polynomials(rolled):
    """Polynomials with known roots: s^3 + s^2 + 2 s + 24 = (s + 3)(s^2 - 2 s + 8) has
    roots 1 +- i sqrt(7) (unstable); (s + 0.001)(s + 2)(s + 3) is stable, and unstable for
    a threshold below its slowest root, Re(s) < -0.002."""
    # chi[k, 0] = coefficient of sigma^k at any U (no U dependence).
    unstable = jnp.array([[24.0], [2.0], [1.0], [1.0]])
    stable = jnp.asarray(np.poly([-0.001, -2.0, -3.0])[::-1, None].copy())
    assert not bool(routh_stable(unstable, 1.0, 0.0, rolled))
    assert bool(routh_stable(stable, 1.0, 0.0, rolled))
    assert bool(routh_stable(stable, 1.0, 1e-3, rolled))
    assert not bool(routh_stable(stable, 1.0, -2e-3, rolled))


@pytest.mark.parametrize("dofs, wake", list(itertools.product(DOF_SETS[:3], ["jones", "fit"])))
def test_hurwitz_determinant_is_orlandos_product_of_root_sums(dofs, wake):
    """Orlando's formula (Gantmacher, *The Theory of Matrices* II, ch. XV, sec. 7):
    the next-to-last Hurwitz determinant of a monic polynomial of degree m is
    (-1)^(m(m-1)/2) prod_{i<j} (s_i + s_j); roots from NumPy's eigvals of A(U)/U, shifted."""
    lags, tol = WAKES[wake], 1e-10  # the solver's growth tolerance
    for section in random_sections(2, 3, dofs):
        coefficients = state_matrix_coefficients(section, lags)
        chi = characteristic_polynomial(coefficients, section.n_dof, lags.poles)
        for speed in (0.4, 1.3, 3.1):
            roots = np.linalg.eigvals(np.asarray(coefficients.at(speed))) / speed - tol / speed
            m = roots.size
            pairs = [roots[i] + roots[j] for i in range(m) for j in range(i + 1, m)]
            expected = (-1.0) ** (m * (m - 1) // 2) * np.prod(pairs)
            # The shift is applied to first order in tol / U (see routh_stable): exact
            # to round-off for tol = 1e-10.
            ours = float(hurwitz_determinant(chi, speed, tol))
            assert ours == pytest.approx(expected.real, rel=1e-5)
            assert abs(expected.imag) <= 1e-9 * abs(expected)


@pytest.mark.parametrize("rolled", [False, True], ids=["unrolled", "rolled"])
def test_hurwitz_margin_slope_matches_numpy_pair_sums(rolled):
    """h'(U) that hurwitz_screen reports equals d/dU of Orlando's
    log |prod_{i<j} (lambda_i + lambda_j)| - (n_lag (n_lag - 1) / 2) log U, the margin
    written in NumPy's eigenvalues (all pairs; h's definition), by central
    differences; on the hump section of issue 11."""
    lags = jf.FIT8
    section = jf.thin_plate_section(-0.4748, 0.2694, 1.9272, 0.955, structural_damping=0.005)
    coefficients = state_matrix_coefficients(section, lags)
    chi = characteristic_polynomial(coefficients, 3, lags.poles)
    n_lag = lags.poles.shape[0]

    def log_margin(u):
        lam = np.linalg.eigvals(np.asarray(coefficients.at(u)))
        pairs = lam[:, None] + lam[None, :]
        total = np.sum(np.log(np.abs(pairs[np.triu_indices(lam.size, 1)])))
        return total - n_lag * (n_lag - 1) / 2 * np.log(u)

    speeds = np.array([0.3, 0.38, 0.405, 0.5, 0.55, 0.62, 0.66])
    _, _, slope = hurwitz_screen(chi, jnp.asarray(speeds), 0.0, n_lag, True, rolled)
    step = 1e-5
    numpy_slope = [
        (log_margin(u * (1 + step)) - log_margin(u * (1 - step))) / (2 * step * u) for u in speeds
    ]
    np.testing.assert_allclose(np.asarray(slope), numpy_slope, rtol=1e-6)


@pytest.mark.slow
def test_rolled_and_unrolled_routh_arrays_agree():
    """Consistency check (two code paths, not validation): the Routh array rolled into a
    loop is the written-out one's arithmetic, so the Hurwitz margins and their slopes
    agree to round-off and the flutter solve with ``rolled_routh`` gives the default's
    onset."""
    lags = jf.FIT8
    speeds = jnp.linspace(0.01, 5.0, 101)
    for section in random_sections(3, 3, "plunge,pitch,camber"):
        coefficients = state_matrix_coefficients(section, lags)
        chi = characteristic_polynomial(coefficients, 3, lags.poles)
        unrolled = hurwitz_screen(chi, speeds, 1e-10, 8, True, False)
        rolled = hurwitz_screen(chi, speeds, 1e-10, 8, True, True)
        np.testing.assert_array_equal(np.asarray(rolled[0]), np.asarray(unrolled[0]))
        # Round-off differs (XLA contracts multiply-adds differently in a loop body and
        # in straight-line code), and the slope amplifies it by the dips' sharpness.
        for ours, theirs in zip(rolled[1:], unrolled[1:], strict=True):
            np.testing.assert_allclose(np.asarray(ours), np.asarray(theirs), rtol=1e-9, atol=1e-12)
        default = jf.flutter_speed(section, lags)
        looped = jf.flutter_speed(section, lags, options=jf.SolverOptions(rolled_routh=True))
        assert int(looped.status) == int(default.status)
        assert float(looped.speed) == pytest.approx(float(default.speed), rel=1e-12)
