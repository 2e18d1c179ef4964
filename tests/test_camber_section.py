"""A section with N polynomial camber modes (:mod:`jaxflutter.models.camber_section`).

References: the Legendre polynomials and plate radii of gyration in closed form
(``psi_n = P_n`` made monic; ``r_n^2 = (1/2) int psi_n^2 dx``, integrated by SciPy);
the plunge spring's energy at the elastic axis (closed form); the limit of a camber
mode made rigid; NumPy's eigenvalues (dense scan) for the lowest onset; central finite
differences for gradients. Consistency checks (two code paths of this package) are named.
"""

from __future__ import annotations

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate
from numpy.polynomial import polynomial as P

import jaxflutter as jf
from jaxflutter.models.camber_section import (
    camber_mode_names,
    camber_section,
    legendre_camber_shapes,
    plate_radius_of_gyration,
)

from .conftest import camber_alone_reference, slow_except
from .test_system import numpy_lowest_onset


@pytest.fixture(autouse=True)
def _drop_compiled_programs():
    yield
    jax.clear_caches()


def test_legendre_shapes_are_monic_legendre_polynomials():
    """psi_2 = x^2 - 1/3, psi_3 = x^3 - 3x/5, psi_4 = x^4 - 6x^2/7 + 3/35 (the issue's list)."""
    psi2, psi3, psi4 = legendre_camber_shapes(3)
    np.testing.assert_allclose(psi2, [-1 / 3, 0, 1], atol=1e-15)
    np.testing.assert_allclose(psi3, [0, -3 / 5, 0, 1], atol=1e-15)
    np.testing.assert_allclose(psi4, [3 / 35, 0, -6 / 7, 0, 1], atol=1e-15)
    assert camber_mode_names(3) == ("camber", "camber3", "camber4")


def test_plate_inertia_is_orthogonal_with_the_closed_form_radii():
    """Uniform plate: r_n^2 = 4/45, 4/175, ...; modes orthogonal to 1, x and each other."""
    section = camber_section(0.25, 0.2, 1.0, [1.0] * 5)
    mass = np.asarray(section.to_system().mass)
    radii = [
        0.5 * scipy.integrate.quad(lambda x, c=s: P.polyval(x, c) ** 2, -1, 1)[0]
        for s in legendre_camber_shapes(5)
    ]
    np.testing.assert_allclose(radii[:2], [4 / 45, 4 / 175], rtol=1e-14)
    np.testing.assert_allclose(
        [plate_radius_of_gyration(n) for n in range(2, 7)], radii, rtol=1e-12
    )
    # Power-basis products of psi_6 sum O(1) terms to 4e-4: round-off near 1e-13 relative.
    closed_form = [plate_radius_of_gyration(n) for n in range(2, 7)]
    np.testing.assert_allclose(np.diag(mass)[2:], closed_form, rtol=1e-12)
    np.testing.assert_allclose(mass[:2, :2], [[1, -0.25], [-0.25, 1 / 3 + 0.0625]], rtol=1e-15)
    off = mass - np.diag(np.diag(mass))
    off[:2, :2] = 0.0
    np.testing.assert_allclose(off, 0.0, atol=1e-15)


#: The default tier's cases of the next test (the slow tier runs all eight).
_FAST_LEGENDRE = {(-0.4, "plunge,pitch,camber"), (0.1, "camber")}


@pytest.mark.parametrize(
    ("a", "dofs"),
    slow_except(
        _FAST_LEGENDRE,
        itertools.product(
            (-0.4, 0.1), ("plunge,pitch,camber", "pitch,camber", "plunge,camber", "camber")
        ),
    ),
)
def test_one_legendre_mode_is_the_papers_section(a, dofs):
    """Consistency: with psi_2 alone every matrix equals the 3-dof Section's."""
    kwargs = dict(dofs=dofs, structural_damping=0.01)
    reference = jf.thin_plate_section(a, 0.3, 0.7, 1.3, **kwargs).to_system()
    ours = camber_section(a, 0.3, 0.7, 1.3, **kwargs).to_system()
    assert ours.dof_names == reference.dof_names
    assert ours.reference_dof == reference.reference_dof
    for x, y in zip(
        jax.tree_util.tree_leaves(ours), jax.tree_util.tree_leaves(reference), strict=True
    ):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-14, atol=1e-15)


def test_plunge_spring_couples_every_mode_at_the_elastic_axis():
    """K from the spring energy wz^2 (zeta + sum psi_n(a) delta_n)^2 / 2 plus r_n^2 sigma_n^2."""
    a, wz, sigma = 0.3, 0.8, np.array([1.2, 2.0, 3.1])
    stiffness = np.asarray(camber_section(a, 0.2, wz, sigma).to_system().stiffness)
    at_axis = np.array([P.polyval(a, s) for s in legendre_camber_shapes(3)])
    radii = np.array([4 / 45, 4 / 175, plate_radius_of_gyration(4)])
    spring = np.concatenate([[1.0, 0.0], at_axis])
    expected = wz**2 * np.outer(spring, spring)
    expected[1, 1] += 1 / 3 + a * a
    expected[2:, 2:] += np.diag(radii * sigma**2)
    np.testing.assert_allclose(stiffness, expected, rtol=1e-14, atol=1e-16)


@pytest.mark.slow
def test_two_modes_lowest_onset_matches_a_numpy_scan():
    """Lowest onset of a 4-dof section: the certified solve against NumPy's eig scan."""
    section = camber_section(-0.2, 0.2, 0.8, [1.4, 2.5])
    result = jf.flutter_speed(section, jf.FIT8, vmax=4.0)
    assert jf.Status(int(result.status)) == jf.Status.CONVERGED
    reference = numpy_lowest_onset(section.to_system(), jf.FIT8, 4.0)
    np.testing.assert_allclose(float(result.speed), reference, rtol=1e-8)


def test_eigenvector_names_follow_the_modes():
    section = camber_section(0.0, 0.2, 1.0, [1.1, 2.0, 3.0])
    assert section.dof_names == ("plunge", "pitch", "camber", "camber3", "camber4")
    assert section.reference_dof == 2


def _rigid_limit_gap(sigma3: float) -> float:
    base = jf.flutter_speed(camber_section(-0.2, 0.2, 0.8, [1.4]), jf.FIT8, vmax=4.0)
    more = jf.flutter_speed(camber_section(-0.2, 0.2, 0.8, [1.4, sigma3]), jf.FIT8, vmax=4.0)
    return abs(float(more.speed) - float(base.speed))


@pytest.mark.slow
def test_a_stiff_extra_mode_tends_to_the_one_mode_section():
    """Limit: psi_3 made rigid (sigma_3 -> inf) leaves the 3-dof flutter speed; the gap falls
    like 1/sigma_3^2 (the static correction of a stiff mode), so doubling sigma_3 quarters it."""
    gaps = [_rigid_limit_gap(s) for s in (10.0, 20.0, 40.0)]
    assert gaps[0] > gaps[1] > gaps[2]
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.1)


@pytest.mark.slow
def test_a_change_of_camber_basis_leaves_the_flutter_speed():
    """Covariance: shapes (psi_2 + psi_3, psi_3) with the mass and stiffness carried over
    (T^T M T) describe the same airfoil, so the same flutter speed and frequency."""
    psi2, psi3 = legendre_camber_shapes(2)
    base = camber_section(-0.2, 0.2, 0.8, [1.4, 2.5])
    mixed_shape = tuple(np.pad(psi2, (0, 1)) + np.asarray(psi3))
    t = np.array([[1.0, 0.0], [1.0, 1.0]])  # old coordinates = t @ new
    mixed = camber_section(
        -0.2,
        0.2,
        0.8,
        [1.0, 1.0],
        camber_shapes=[mixed_shape, psi3],
        camber_inertia=t.T @ np.asarray(base.camber_inertia) @ t,
        camber_stiffness=t.T @ np.asarray(base.camber_stiffness) @ t,
    )
    ours = jf.flutter_speed(mixed, jf.FIT8, vmax=4.0)
    reference = jf.flutter_speed(base, jf.FIT8, vmax=4.0)
    np.testing.assert_allclose(float(ours.speed), float(reference.speed), rtol=1e-9)
    np.testing.assert_allclose(float(ours.frequency), float(reference.frequency), rtol=1e-8)


@pytest.mark.slow
def test_flutter_speed_gradient_over_the_camber_stiffness_matches_finite_differences():
    def speed(stiffness):
        section = camber_section(-0.2, 0.2, 0.8, [1.4, 2.5]).replace(camber_stiffness=stiffness)
        return jf.flutter_speed(section, jf.FIT8, vmax=4.0).speed

    k0 = jnp.asarray(camber_section(-0.2, 0.2, 0.8, [1.4, 2.5]).camber_stiffness)
    k0 = k0.at[0, 1].set(0.01).at[1, 0].set(0.01)
    grad = np.asarray(jax.grad(speed)(k0))
    step = 1e-6
    for i, j in [(0, 0), (1, 1), (0, 1)]:
        e = np.zeros((2, 2))
        e[i, j] = e[j, i] = step
        fd = (float(speed(k0 + e)) - float(speed(k0 - e))) / (2 * step)
        analytic = grad[i, j] + (grad[j, i] if i != j else 0.0)
        np.testing.assert_allclose(analytic, fd, rtol=1e-5)


@pytest.mark.slow
def test_vmap_over_camber_frequencies():
    """A batch built inside vmap gives the per-section results (consistency)."""
    ratios = jnp.array([[1.4, 2.5], [1.1, 3.0]])

    def speed(sigma):
        return jf.flutter_speed(camber_section(-0.2, 0.2, 0.8, sigma), jf.FIT8, vmax=4.0).speed

    batched = np.asarray(jax.vmap(speed)(ratios))
    single = [float(speed(r)) for r in ratios]
    np.testing.assert_allclose(batched, single, rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        (dict(camber_frequency_ratios=[1.0, 2.0], camber_modes=3), "one value per camber mode"),
        (dict(camber_frequency_ratios=[1.0, 2.0, 3.0], camber_modes=2), "one value per"),
        (dict(camber_shapes=[(0.0, 1.0)]), "degree >= 2"),
        (dict(camber_shapes=[(-1 / 3, 0, 1), (-1 / 3, 0, 1)]), "linearly independent"),
        (dict(camber_shapes=[(0, 0, 1), (-1, 2, 1)]), "linearly independent"),
        (dict(camber_shapes=["abc"]), "polynomial coefficients"),
        (dict(camber_modes=9), r"camber_modes must be an integer in \[1, 8\]"),
        (dict(camber_frequency_ratios=[1.0, 200.0]), "camber_frequency_ratios"),
        (dict(camber_inertia=[[-1.0]]), "positive definite"),
        (dict(dofs="plunge,camber5"), "unknown dof"),
        (dict(kappa=-1.0), "kappa"),
        (dict(a=1.5), "a must be in"),
    ],
)
def test_bad_input_is_refused_naming_the_parameter(kwargs, words):
    args = dict(a=0.0, kappa=0.2, plunge_frequency_ratio=1.0, camber_frequency_ratios=1.2)
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        camber_section(**args)


@pytest.mark.parametrize("kappa", slow_except({0.2}, [0.05, 0.2]))
def test_camber_alone_with_psi2_is_eq16_17(kappa):
    """psi_2 alone (plunge, pitch and psi_3 left out): the paper's closed form, Eq. (16)-(17)."""
    k_f, _, v_f = camber_alone_reference(kappa)
    section = camber_section(0.0, kappa, 1.0, [1.0, 3.0], dofs="camber")
    r = jf.flutter_speed(section, jf.FIT8)
    assert jf.Status(int(r.status)) == jf.Status.CONVERGED
    assert float(r.speed) == pytest.approx(v_f, rel=1e-3)
    assert float(r.reduced_frequency) == pytest.approx(k_f, rel=1e-3)


def test_structural_matrices_are_symmetric():
    system = camber_section(0.3, 0.2, 0.8, [1.2, 2.0, 3.1], structural_damping=0.01).to_system()
    for name in ("mass", "stiffness", "hysteretic_damping", "apparent_mass"):
        m = np.asarray(getattr(system, name))
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-15 * np.abs(m).max(), err_msg=name)


@pytest.mark.slow
@pytest.mark.parametrize("n_modes", [2, 3])
def test_flutter_speed_gradient_over_every_section_field_matches_finite_differences(n_modes):
    """4 and 5 dofs: d V_F / d(every leaf of the CamberSection) against central differences."""
    base = camber_section(-0.2, 0.2, 0.8, [1.4, 2.5, 3.5][:n_modes], structural_damping=0.01)
    leaves, treedef = jax.tree_util.tree_flatten(base)

    def speed(*values):
        return jf.flutter_speed(
            jax.tree_util.tree_unflatten(treedef, values), jf.FIT8, vmax=4.0
        ).speed

    grads = jax.grad(speed, argnums=tuple(range(len(leaves))))(*leaves)
    symmetric = {"camber_inertia", "camber_stiffness"}
    names = [str(path[0].name) for path, _ in jax.tree_util.tree_flatten_with_path(base)[0]]
    for i, (leaf, grad) in enumerate(zip(leaves, grads, strict=True)):
        leaf, grad = np.asarray(leaf, dtype=float), np.asarray(grad)
        for index in np.ndindex(leaf.shape):
            # A symmetric matrix moves as one: entries (i, j) and (j, i) together.
            if names[i] in symmetric and index[0] > index[1]:
                continue
            pair = {index, index[::-1]} if names[i] in symmetric else {index}
            step = 1e-6 * max(1.0, abs(float(leaf[index])))
            plus, minus = leaf.copy(), leaf.copy()
            for where in pair:
                plus[where] += step
                minus[where] -= step
            args_p = list(leaves)
            args_m = list(leaves)
            args_p[i], args_m[i] = plus, minus
            fd = (float(speed(*args_p)) - float(speed(*args_m))) / (2 * step)
            g = sum(float(grad[where]) for where in pair)
            assert g == pytest.approx(fd, rel=1e-4, abs=1e-7), (names[i], index, g, fd)
