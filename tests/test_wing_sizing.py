"""Spanwise rib sizing (opt/wing_sizing.py) against SciPy's SLSQP on a two-station version.

The optax augmented-Lagrangian loop and SciPy's SLSQP (a different algorithm, given
the same objective and constraint functions with their JAX gradients) must find the
same optimum; the optimum must meet the requirement by the independent V-g check.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from jaxflutter.models.wing import wing
from opt.sizing import OptStatus, SizingOptions
from opt.wing_sizing import envelope_damping, minimum_rib_mass_jit

from .wing_reference import GOLAND

ALTITUDES = jnp.array([0.0, 8000.0])
DIVE = 100.0
BOUNDS = (0.004, 0.03)
OPTIONS = SizingOptions(tolerance=1e-6, constraint_tolerance=1e-6)


def _wing(thickness):
    return wing(**GOLAND, camber_modes=1, rib_thickness=thickness, rib_width_fraction=0.25,
                structural_damping=0.02, n_elements=6, n_modes=4)  # fmt: skip


@pytest.mark.slow
def test_two_station_optimum_matches_slsqp():
    w0 = _wing(np.array([0.015, 0.015]))
    result = minimum_rib_mass_jit(w0, ALTITUDES, DIVE, BOUNDS, options=OPTIONS)
    assert int(result.status) == OptStatus.CONVERGED

    scale = float(w0.replace(rib_thickness=jnp.full(2, BOUNDS[1])).rib_mass())

    def mass(t):
        return w0.replace(rib_thickness=t).rib_mass() / scale

    def margin(t):
        return -envelope_damping(w0.replace(rib_thickness=t), ALTITUDES, DIVE) / 0.01

    f, df = jax.jit(mass), jax.jit(jax.grad(mass))
    c, dc = jax.jit(margin), jax.jit(jax.grad(margin))
    ref = scipy.optimize.minimize(
        lambda t: float(f(jnp.asarray(t))),
        np.array([0.015, 0.015]),
        jac=lambda t: np.asarray(df(jnp.asarray(t))),
        constraints=[
            {
                "type": "ineq",
                "fun": lambda t: float(c(jnp.asarray(t))),
                "jac": lambda t: np.asarray(dc(jnp.asarray(t))),
            }
        ],  # fmt: skip
        bounds=[BOUNDS, BOUNDS],
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 200},
    )
    assert ref.success
    np.testing.assert_allclose(np.asarray(result.thickness), ref.x, rtol=1e-3)
    assert float(result.rib_mass) == pytest.approx(float(f(jnp.asarray(ref.x))) * scale, rel=1e-4)
    # The requirement holds by the V-g flutter speed (exact C(k)) at every altitude.
    assert np.all(np.asarray(result.margins) >= -1e-3)
