"""Spanwise rib sizing (opt/wing_sizing.py) against SciPy's SLSQP on a two-station version.

The SQP loop (opt/sqp.py), the optax augmented-Lagrangian loop and SciPy's SLSQP (a
third implementation, given the same objective and constraint functions with their JAX
gradients) must find the same optimum; the optimum must meet the requirement by the
independent V-g check.
"""

from __future__ import annotations

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from jaxflutter.models.wing import wing
from opt.sizing import OptStatus, SizingOptions
from opt.wing_sizing import envelope_damping, minimum_rib_mass, minimum_rib_mass_jit

from .wing_reference import GOLAND

ALTITUDES = jnp.array([0.0, 8000.0])
DIVE = 100.0
BOUNDS = (0.004, 0.03)
OPTIONS = SizingOptions(tolerance=1e-6, constraint_tolerance=1e-6)


def _wing(thickness):
    return wing(**GOLAND, camber_modes=1, rib_thickness=thickness, rib_width_fraction=0.25,
                structural_damping=0.02, n_elements=6, n_modes=4)  # fmt: skip


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        (dict(bounds=(0.03, 0.004)), "bounds: need 0 < t_min < t_max (m)"),
        (dict(bounds=(0.0, 0.03)), "bounds: need 0 < t_min < t_max (m)"),
        (dict(algorithm="newton"), "algorithm: must be 'sqp' or 'al'"),
        (dict(constraint="mass"), "constraint: must be 'ks' or 'flutter'"),
    ],
)
def test_bad_input_is_refused_naming_the_parameter(changes, words):
    """Checked before anything compiles, with the parameter's name and allowed range."""
    arguments = dict(bounds=BOUNDS) | changes
    with pytest.raises(ValueError, match=re.escape(words)):
        minimum_rib_mass(_wing(np.array([0.015, 0.015])), ALTITUDES, DIVE, **arguments)


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["sqp", "al"])
def test_two_station_optimum_matches_slsqp(algorithm):
    w0 = _wing(np.array([0.015, 0.015]))
    result = minimum_rib_mass_jit(w0, ALTITUDES, DIVE, BOUNDS, options=OPTIONS,
                                  algorithm=algorithm)  # fmt: skip
    assert int(result.status) == OptStatus.CONVERGED

    scale = float(w0.replace(rib_thickness=jnp.full(2, BOUNDS[1])).rib_mass())
    lower, width = BOUNDS[0], BOUNDS[1] - BOUNDS[0]

    # SLSQP in the same scaled variables z = (t - t_min) / (t_max - t_min) as the loops
    # (in metres its line search fails on the badly scaled gradient).
    def mass(z):
        return w0.replace(rib_thickness=lower + width * z).rib_mass() / scale

    def margin(z):
        return -envelope_damping(w0.replace(rib_thickness=lower + width * z), ALTITUDES,
                                 DIVE) / 0.01  # fmt: skip

    f, df = jax.jit(mass), jax.jit(jax.grad(mass))
    c, dc = jax.jit(margin), jax.jit(jax.grad(margin))
    ref = scipy.optimize.minimize(
        lambda z: float(f(jnp.asarray(z))),
        np.full(2, (0.015 - lower) / width),
        jac=lambda z: np.asarray(df(jnp.asarray(z))),
        constraints=[
            {
                "type": "ineq",
                "fun": lambda z: float(c(jnp.asarray(z))),
                "jac": lambda z: np.asarray(dc(jnp.asarray(z))),
            }
        ],  # fmt: skip
        bounds=[(0.0, 1.0)] * 2,
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 200},
    )
    assert ref.success
    thickness = lower + width * ref.x
    np.testing.assert_allclose(np.asarray(result.thickness), thickness, rtol=1e-3)
    assert float(result.rib_mass) == pytest.approx(float(f(jnp.asarray(ref.x))) * scale, rel=1e-4)
    # The requirement holds by the V-g flutter speed (exact C(k)) at every altitude.
    assert np.all(np.asarray(result.margins) >= -1e-3)
