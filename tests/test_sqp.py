"""The SQP loop (opt/sqp.py): its QP solver against SciPy, the loop on Hock-Schittkowski problems.

References:
    Hock, W. and Schittkowski, K. (1981), *Test Examples for Nonlinear Programming
    Codes*, Lecture Notes in Economics and Mathematical Systems 187, Springer:
    problems 21, 35 and 43 (Rosen-Suzuki) with their published solutions.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from opt.sizing import OptStatus
from opt.sqp import SQPOptions, quadratic_program, sqp_loop


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_quadratic_program_matches_scipy(seed):
    """A strictly convex QP with two general rows and bounds on every variable vs SLSQP."""
    rng = np.random.default_rng(seed)
    n = 6
    M = rng.normal(size=(n, n))
    P = M @ M.T + 0.1 * np.eye(n)
    q = rng.normal(size=n)
    G = np.vstack([rng.normal(size=(2, n)), np.eye(n), -np.eye(n)])
    h = np.concatenate([rng.normal(size=2), np.full(2 * n, 0.5)])
    x, z, converged = jax.jit(quadratic_program)(*map(jnp.asarray, (P, q, G, h)))
    ref = scipy.optimize.minimize(
        lambda x: 0.5 * x @ P @ x + q @ x,
        np.zeros(n),
        jac=lambda x: P @ x + q,
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert ref.success and bool(converged)
    np.testing.assert_allclose(np.asarray(x), ref.x, atol=1e-7)
    # KKT: stationarity with non-negative multipliers, complementary to the slacks.
    z = np.asarray(z)
    assert np.all(z >= 0)
    np.testing.assert_allclose(P @ np.asarray(x) + q + G.T @ z, 0.0, atol=1e-9)
    np.testing.assert_allclose(z * (h - G @ np.asarray(x)), 0.0, atol=1e-9)


def _solve(objective, constraints, lower, upper, start, n_con):
    lower, upper = jnp.asarray(lower, float), jnp.asarray(upper, float)

    def physical(z):
        return lower + (upper - lower) * z

    def evaluate(z):
        x = physical(z)
        f = objective(x)
        return f, constraints(x), f, jnp.asarray(jnp.nan), jnp.asarray(0, jnp.int32)

    z0 = (jnp.asarray(start, float) - lower) / (upper - lower)
    state = jax.jit(lambda z: sqp_loop(evaluate, z, n_con, SQPOptions(), physical))(z0)
    return state, np.asarray(physical(state.base.z))


def test_hs21_bound_and_linear_constraint():
    """HS 21: x* = (2, 0), f* = -99.96; the lower bound on x1 is active."""
    state, x = _solve(
        lambda x: 0.01 * x[0] ** 2 + x[1] ** 2 - 100.0,
        lambda x: jnp.stack([10.0 * x[0] - x[1] - 10.0]),
        [2.0, -50.0],
        [50.0, 50.0],
        [-1.0 + 3.0, -1.0],  # HS's start (-1, -1), x1 moved into its bounds
        1,
    )
    assert int(state.status) == OptStatus.CONVERGED
    np.testing.assert_allclose(x, [2.0, 0.0], atol=1e-6)
    assert float(state.base.f) == pytest.approx(-99.96, abs=1e-7)


def test_hs35_quadratic_with_linear_constraint():
    """HS 35: x* = (4/3, 7/9, 4/9), f* = 1/9."""
    state, x = _solve(
        lambda x: 9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2 + 2 * x[1] ** 2
        + x[2] ** 2 + 2 * x[0] * x[1] + 2 * x[0] * x[2],
        lambda x: jnp.stack([3.0 - x[0] - x[1] - 2.0 * x[2]]),
        [0.0] * 3,
        [3.0] * 3,
        [0.5] * 3,
        1,
    )  # fmt: skip
    assert int(state.status) == OptStatus.CONVERGED
    np.testing.assert_allclose(x, [4 / 3, 7 / 9, 4 / 9], atol=1e-6)
    assert float(state.base.f) == pytest.approx(1 / 9, abs=1e-7)


def test_hs43_rosen_suzuki_three_nonlinear_constraints():
    """HS 43 (Rosen-Suzuki): x* = (0, 1, 2, -1), f* = -44, two constraints active."""
    state, x = _solve(
        lambda x: x[0] ** 2 + x[1] ** 2 + 2 * x[2] ** 2 + x[3] ** 2
        - 5 * x[0] - 5 * x[1] - 21 * x[2] + 7 * x[3],
        lambda x: jnp.stack([
            8 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - x[3] ** 2 - x[0] + x[1] - x[2] + x[3],
            10 - x[0] ** 2 - 2 * x[1] ** 2 - x[2] ** 2 - 2 * x[3] ** 2 + x[0] + x[3],
            5 - 2 * x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - 2 * x[0] + x[1] + x[3],
        ]),
        [-5.0] * 4,
        [5.0] * 4,
        [0.0] * 4,
        3,
    )  # fmt: skip
    assert int(state.status) == OptStatus.CONVERGED
    np.testing.assert_allclose(x, [0.0, 1.0, 2.0, -1.0], atol=1e-5)
    assert float(state.base.f) == pytest.approx(-44.0, abs=1e-6)
    # The second constraint is inactive at x*: its multiplier vanishes.
    assert float(state.lam[1]) == pytest.approx(0.0, abs=1e-6)
