"""The cantilever wing model (models/wing.py): structure, strips, modes and input checks.

References: the Goland wing's properties (Goland 1945, J. Appl. Mech. 12); closed-form
uncoupled frequencies of a uniform clamped-free beam, bending ``1.8751^2 sqrt(EI / (m L^4))``
and torsion ``(pi / 2) sqrt(GJ / (I_alpha L^2))``; SciPy's ``eigh``; the plate closed forms.
Flutter solves are in tests/test_wing_flutter.py.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from jaxflutter.models.wing import Wing, mode_fields, wing
from jaxflutter.study.wing import wing_modes

from .wing_reference import GOLAND


@pytest.fixture(scope="module")
def goland() -> Wing:
    return wing(**GOLAND)


def test_uncoupled_frequencies_closed_form():
    """No static unbalance: first bending and torsion equal the clamped-free closed forms."""
    g = dict(GOLAND, cg_offset=0.0)
    frequencies = np.asarray(wing_modes(wing(**g)).frequencies)
    beta_l = scipy.optimize.brentq(lambda x: 1 + math.cos(x) * math.cosh(x), 1.0, 3.0)
    L = g["semi_span"]
    bending = beta_l**2 * math.sqrt(g["bending_stiffness"] / (g["mass_per_span"] * L**4))
    torsion = 0.5 * math.pi * math.sqrt(g["torsion_stiffness"] / (g["inertia_per_span"] * L**2))
    assert bending == pytest.approx(49.49, abs=0.01)  # the quoted values
    assert torsion == pytest.approx(87.09, abs=0.01)
    assert frequencies[0] == pytest.approx(bending, rel=1e-5)
    assert frequencies[1] == pytest.approx(torsion, rel=1e-6)


def test_rib_plate_stiffness_equals_frequency_input():
    """Consistency check: ribs given by their plate give the same system as ribs given by
    the camber frequency that plate has (``omega^2 = K_plate b^2 / (m b^2 r^2)``)."""
    from jaxflutter.structure.ribs import rib_camber_stiffness

    t, E, nu, fraction = 0.01, 70e9, 0.3, 0.5
    shapes = ((-1.0 / 3.0, 0.0, 1.0),)
    plate = float(rib_camber_stiffness(shapes, t, E, nu, GOLAND["semi_chord"])[0, 0])
    b, m = GOLAND["semi_chord"], GOLAND["mass_per_span"]
    omega = math.sqrt(plate * b * b * fraction / (m * b * b * 4.0 / 45.0))
    a = wing(**GOLAND, camber_modes=1, rib_thickness=t, rib_modulus=E, rib_poisson=nu,
             rib_width_fraction=fraction, n_elements=4, n_modes=3).to_system()  # fmt: skip
    f = wing(**GOLAND, camber_modes=1, camber_frequency=omega, n_elements=4, n_modes=3).to_system()
    np.testing.assert_allclose(np.asarray(a.stiffness), np.asarray(f.stiffness), rtol=1e-12,
                               atol=1e-12 * float(np.max(np.abs(f.stiffness))))  # fmt: skip


def test_rib_mass_closed_form():
    w = wing(**GOLAND, camber_modes=1, rib_thickness=0.01, rib_density=2700.0,
             rib_width_fraction=0.25)  # fmt: skip
    expected = 2700.0 * 0.01 * 2 * GOLAND["semi_chord"] * 0.25 * GOLAND["semi_span"]
    assert float(w.rib_mass()) == pytest.approx(expected, rel=1e-12)


def test_mode_fields_clamped_root_and_bending_shape(goland):
    """The first mode is bending-dominated, zero at the root, largest at the tip."""
    modes = wing_modes(goland)
    w = np.asarray(modes.deflection[0])
    assert w[0] == 0.0 and np.asarray(modes.twist[0])[0] == 0.0
    assert np.argmax(np.abs(w)) == w.size - 1
    y, w2, _, _ = mode_fields(goland, modes.coordinates[0])
    np.testing.assert_allclose(np.asarray(w2), w, rtol=1e-12, atol=1e-15)
    assert float(y[-1]) == pytest.approx(GOLAND["semi_span"])


def test_merged_wake_channels_same_loads(goland):
    """Consistency check: the merged wake channels of a uniform chord give the same Q(k)."""
    from jaxflutter.aero.theodorsen import theodorsen
    from jaxflutter.system import frequency_domain_aero

    merged = goland.to_system()
    split = goland.replace(uniform_chord=False).to_system()
    assert merged.n_channels == merged.n_dof < split.n_channels
    for k in (0.1, 0.5, 2.0):
        np.testing.assert_allclose(
            np.asarray(frequency_domain_aero(merged, k, theodorsen)),
            np.asarray(frequency_domain_aero(split, k, theodorsen)),
            rtol=1e-12,
            atol=1e-12 * float(np.max(np.abs(frequency_domain_aero(split, k, theodorsen)))),
        )


def test_tapered_wing_static_checks():
    """Strip semi-chords on the wake scale; the in-vacuo modes are those of SciPy's eigh."""
    w = wing(**dict(GOLAND, semi_chord=[1.0, 0.5], mass_per_span=[40.0, 20.0],
                    inertia_per_span=[10.0, 2.5]), n_elements=8, n_modes=None)  # fmt: skip
    s = w.to_system()
    assert not w.uniform_chord
    from jaxflutter.structure.beam import beam_tables

    eta = beam_tables(8).eta  # every Gauss point is a strip; b falls linearly 1 -> 0.5 m
    np.testing.assert_allclose(np.asarray(s.wake_scale), 1.0 - 0.5 * eta, rtol=1e-12)
    fe = w.finite_element_matrices()
    ref = np.sqrt(scipy.linalg.eigh(np.asarray(fe["stiffness"]), np.asarray(fe["mass"]),
                                    eigvals_only=True))  # fmt: skip
    np.testing.assert_allclose(np.asarray(wing_modes(w).frequencies), ref, rtol=1e-9)


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(semi_span=-1.0), "semi_span"),
        (dict(bending_stiffness=[1e6, -1.0]), "bending_stiffness"),
        (dict(elastic_axis=1.5), "elastic_axis"),
        (dict(inertia_per_span=0.1), "inertia_per_span"),
        (dict(torsion_stiffness=float("nan")), "torsion_stiffness"),
    ],
)
def test_bad_input_names_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        wing(**dict(GOLAND, **change))


def test_ribs_need_one_source():
    with pytest.raises(ValueError, match="camber_frequency and rib_thickness"):
        wing(**GOLAND, camber_modes=1)
    with pytest.raises(ValueError, match="camber_frequency"):
        wing(**GOLAND, camber_modes=2, camber_frequency=[100.0, 200.0, 300.0])


def test_lift_corrections_scale_the_circulatory_load(goland):
    """Consistency check: Prandtl-Glauert at M = 0.6 is a lift-slope factor of 1/0.8, and a
    spanwise factor scales each strip's circulation column by its value there."""
    from jaxflutter.structure.beam import beam_tables

    pg = goland.replace(mach=jnp.asarray(0.6)).to_system()
    slope = goland.replace(lift_slope_factor=jnp.array([1.25])).to_system()
    np.testing.assert_allclose(np.asarray(pg.downwash_rate), np.asarray(slope.downwash_rate),
                               rtol=1e-12, atol=1e-14)  # fmt: skip
    base = goland.replace(uniform_chord=False).to_system()
    tip_loss = goland.replace(uniform_chord=False, lift_slope_factor=jnp.array([1.0, 0.5]))
    factor = 1.0 - 0.5 * beam_tables(goland.n_elements).eta
    np.testing.assert_allclose(np.asarray(tip_loss.to_system().circulation),
                               np.asarray(base.circulation) * factor[None, :], rtol=1e-12,
                               atol=1e-14)  # fmt: skip
    np.testing.assert_allclose(np.asarray(tip_loss.to_system().apparent_mass),
                               np.asarray(base.apparent_mass), rtol=1e-12)  # fmt: skip


def test_structural_damping_ratio_is_half_g_in_every_mode():
    """In vacuo, each coupled mode of a ribbed wing with skin coupling (nodal camber fields,
    not modes) has the viscous damping ratio ``g / 2`` of the hysteretic ``g`` (closed form of
    ``M q'' + D q' + K q = 0`` with modal ``D``), by NumPy's ``eig`` of the state matrix."""
    g = 0.04
    system = wing(**GOLAND, camber_modes=1, rib_thickness=0.015, rib_width_fraction=0.25,
                  skin_stiffness=3e4, structural_damping=g, n_elements=6,
                  n_modes=4).to_system()  # fmt: skip
    mass = np.asarray(system.mass)
    damping = np.linalg.solve(mass, np.asarray(system.viscous_damping))
    stiffness = np.linalg.solve(mass, np.asarray(system.stiffness))
    n = mass.shape[0]
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-stiffness, -damping]])
    roots = np.linalg.eigvals(state)
    roots = roots[roots.imag > 0]
    assert roots.size == n
    np.testing.assert_allclose(-roots.real / np.abs(roots), g / 2, rtol=1e-9)
