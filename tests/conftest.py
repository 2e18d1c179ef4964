"""Shared fixtures and independent reference values (SciPy), for every test module."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.optimize
import scipy.special

import jaxflutter as jf

#: Every numeric (differentiable) field of a Section, in declaration order.
SECTION_FIELDS = tuple(
    f.name for f in dataclasses.fields(jf.Section) if not f.metadata.get("static", False)
)


def theodorsen_scipy(k):
    """C(k) = H1(k) / (H1(k) + i H0(k)) from SciPy's Hankel functions of the second kind."""
    h0, h1 = scipy.special.hankel2(0, k), scipy.special.hankel2(1, k)
    return h1 / (h1 + 1j * h0)


def camber_alone_reference(kappa: float, r_delta2: float = 4.0 / 45.0):
    """Camber-alone flutter from the paper's closed form, Eq. (16)-(18), with SciPy's C(k).

    Returns ``(k_F, c, V_F*)``: ``k_F`` solves ``k = -6 G(k)/F(k)`` (Eq. 16),
    ``c`` is Eq. (18) and ``V_F* = (k_F^2 + c kappa)^(-1/2)`` (Eq. 17).
    """

    def eq16(k):
        c = theodorsen_scipy(k)
        return k + 6.0 * c.imag / c.real

    k_f = scipy.optimize.brentq(eq16, 0.5, 2.0, xtol=1e-14)
    c = theodorsen_scipy(k_f)
    f, g = c.real, c.imag
    c_coef = ((g / f) ** 2 - abs(c) ** 2 / (3.0 * f) + 0.5) / r_delta2
    return k_f, c_coef, (k_f**2 + c_coef * kappa) ** -0.5


@pytest.fixture
def region_a_section():
    """Fig. 15's section: region A, 3 dof, a = 0, kappa = 0.2, wz = 1, wd = 0.1."""
    return jf.thin_plate_section(0.0, 0.2, 1.0, 0.1)


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
