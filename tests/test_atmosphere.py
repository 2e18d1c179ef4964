"""The International Standard Atmosphere (aero/atmosphere.py) against the standard's tables.

Reference values: ICAO Doc 7488 / ISO 2533 (identical to the U.S. Standard Atmosphere
1976 below 20 km), tabulated against geopotential altitude: temperature, pressure,
density and speed of sound at 0, 5, 11 and 20 km.
"""

from __future__ import annotations

import jax
import numpy as np
import pytest

from jaxflutter.aero.atmosphere import isa

#: altitude (m): (T K, p Pa, rho kg/m^3, a m/s), ISA table values
TABLE = {
    0.0: (288.15, 101325.0, 1.2250, 340.294),
    5000.0: (255.65, 54019.9, 0.73612, 320.529),
    11000.0: (216.65, 22632.1, 0.36392, 295.070),
    20000.0: (216.65, 5474.89, 0.088035, 295.070),
}


@pytest.mark.parametrize("altitude", sorted(TABLE))
def test_table_values(altitude):
    air = isa(altitude)
    t, p, rho, a = TABLE[altitude]
    assert float(air.temperature) == pytest.approx(t, rel=1e-6)
    assert float(air.pressure) == pytest.approx(p, rel=2e-5)
    assert float(air.density) == pytest.approx(rho, rel=5e-5)
    assert float(air.speed_of_sound) == pytest.approx(a, rel=5e-6)


def test_vectorised_and_continuous_at_the_tropopause():
    h = np.array([0.0, 10999.999, 11000.0, 11000.001])
    air = isa(h)
    assert air.density.shape == (4,)
    assert float(air.pressure[1]) == pytest.approx(float(air.pressure[3]), rel=1e-6)


def test_density_derivative_is_hydrostatic():
    """d rho / dh by JAX equals the hydrostatic ``-rho (g/(R T) + dT/dh / T)`` of the model."""
    g0, r = 9.80665, 287.05287
    for h, lapse in ((3000.0, -0.0065), (15000.0, 0.0)):
        air = isa(h)
        slope = jax.grad(lambda x: isa(x).density)(h)
        t, rho = float(air.temperature), float(air.density)
        assert float(slope) == pytest.approx(-rho * (g0 / (r * t) + lapse / t), rel=1e-10)


@pytest.mark.parametrize("bad", [-1.0, 20001.0, float("nan")])
def test_out_of_range(bad):
    with pytest.raises(ValueError, match="altitude"):
        isa(bad)
