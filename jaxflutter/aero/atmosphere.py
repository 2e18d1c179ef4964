"""The International Standard Atmosphere (ISO 2533 / ICAO), sea level to 20 km.

Two layers of geopotential altitude ``h``: the troposphere (``T = 288.15 K -
0.0065 K/m h`` up to 11 km) and the isothermal lower stratosphere
(``T = 216.65 K`` from 11 to 20 km). Pressure follows hydrostatic equilibrium,
``p = p_0 (T / T_0)^(g_0 / (L R))`` below 11 km and ``p_11 exp(-g_0 (h - 11 km) /
(R T_11))`` above; ``rho = p / (R T)`` and the speed of sound ``a = sqrt(gamma R T)``.
Pure JAX, elementwise, differentiable in the altitude.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from .._checks import check_range

__all__ = ["Atmosphere", "isa", "tas_per_eas", "MAX_ALTITUDE", "SEA_LEVEL_DENSITY"]

#: Highest altitude (m) of the two layers modelled here.
MAX_ALTITUDE = 20_000.0

_T0 = 288.15  # K
_P0 = 101_325.0  # Pa
_LAPSE = 0.0065  # K/m
_G0 = 9.80665  # m/s^2
_R = 287.05287  # J/(kg K), dry air
_GAMMA = 1.4
_TROPOPAUSE = 11_000.0  # m
_T11 = _T0 - _LAPSE * _TROPOPAUSE
_P11 = _P0 * (_T11 / _T0) ** (_G0 / (_LAPSE * _R))


class Atmosphere(NamedTuple):
    """Air at an altitude: each field has the altitude's shape."""

    temperature: Float[Array, ...]  #: K
    pressure: Float[Array, ...]  #: Pa
    density: Float[Array, ...]  #: kg/m^3
    speed_of_sound: Float[Array, ...]  #: m/s


def isa(altitude: ArrayLike) -> Atmosphere:
    """ISA air at geopotential ``altitude`` (m, ``0 .. 20000``; any shape).

    Raises:
        ValueError: for a concrete altitude outside ``[0, 20000]`` m.
    """
    check_range("altitude", altitude, 0.0, MAX_ALTITUDE, low_open=False, high_open=False)
    h = jnp.asarray(altitude, dtype=float)
    troposphere = h <= _TROPOPAUSE
    temperature = jnp.where(troposphere, _T0 - _LAPSE * h, _T11)
    low = _P0 * (jnp.where(troposphere, temperature, _T11) / _T0) ** (_G0 / (_LAPSE * _R))
    high = _P11 * jnp.exp(-_G0 * (jnp.maximum(h, _TROPOPAUSE) - _TROPOPAUSE) / (_R * _T11))
    pressure = jnp.where(troposphere, low, high)
    return Atmosphere(
        temperature=temperature,
        pressure=pressure,
        density=pressure / (_R * temperature),
        speed_of_sound=jnp.sqrt(_GAMMA * _R * temperature),
    )


#: Sea-level ISA density (kg/m^3), the reference of equivalent airspeed.
SEA_LEVEL_DENSITY = _P0 / (_R * _T0)


def tas_per_eas(density: ArrayLike) -> Float[Array, ...]:
    """True over equivalent airspeed at air ``density`` (kg/m^3): ``sqrt(rho_0 / rho)``."""
    return jnp.sqrt(SEA_LEVEL_DENSITY / jnp.asarray(density, dtype=float))
