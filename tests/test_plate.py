"""Kirchhoff-plate finite elements and the camber stiffness of Sec. 2.1 / Fig. 3.

References:
    S. Timoshenko and S. Woinowsky-Krieger, *Theory of Plates and Shells*, 2nd ed.
    (McGraw-Hill, 1959), Ch. 1 (cylindrical bending: a long plate bends like a
    beam of rigidity ``D = E t^3 / (12 (1 - nu^2))``) and Sec. 10-11 (pure
    bending, anticlastic surface ``w ∝ x^2 - nu y^2`` of a plate with free edges).
    F. K. Bogner, R. L. Fox and L. A. Schmit, "The generation of interelement-
    compatible stiffness and mass matrices by the use of interpolation formulas",
    Proc. Conf. Matrix Methods in Structural Mechanics, AFFDL-TR-66-80 (1965).
    Euler-Bernoulli cantilever: tip deflection ``P L^3 / (3 EI)`` (line load),
    ``p L^4 / (8 EI)`` (uniform load).
"""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxflutter.cli import main as cli_main
from jaxflutter.structure import plate as P

COARSE = P.PlateMesh(chord_elements=8, half_span_elements=12)


def _unit_pressure(x):
    return jnp.ones_like(x)


def _rigidity(e, t, nu):
    return e * t**3 / (12.0 * (1.0 - nu**2))


def test_element_rigid_modes_and_constant_curvature():
    """BFS element: rigid modes carry no energy; a constant-curvature field has the exact energy."""
    hx, hy, d, nu = 0.7, 0.4, 2.0, 0.3
    k = np.asarray(P.bfs_element_stiffness(hx, hy, d, nu))
    np.testing.assert_allclose(k, k.T, atol=1e-12)
    nodes = [(0.0, 0.0), (hx, 0.0), (0.0, hy), (hx, hy)]
    k1, k2, k3 = 0.3, -1.1, 0.45  # w = (k1 x^2 + k2 y^2) / 2 + k3 x y

    def dofs(fn):  # fn(x, y) -> (w, w_x, w_y, w_xy)
        return np.concatenate([fn(x, y) for x, y in nodes])

    for rigid in (
        lambda x, y: (1.0, 0.0, 0.0, 0.0),
        lambda x, y: (x, 1.0, 0.0, 0.0),
        lambda x, y: (y, 0.0, 1.0, 0.0),
    ):
        np.testing.assert_allclose(k @ dofs(rigid), 0.0, atol=1e-10)
    u = dofs(lambda x, y: (0.5 * (k1 * x * x + k2 * y * y) + k3 * x * y, k1 * x + k3 * y,
                           k2 * y + k3 * x, k3))  # fmt: skip
    energy = 0.5 * hx * hy * d * (k1**2 + k2**2 + 2 * nu * k1 * k2 + 2 * (1 - nu) * k3**2)
    assert 0.5 * u @ k @ u == pytest.approx(energy, rel=1e-12)


def test_wide_cantilever_is_cylindrical_bending():
    """A wide cantilever (chord 20 x span) bends at mid-chord like a beam of rigidity D.

    Timoshenko & Woinowsky-Krieger Ch. 1: tip line load q, ``w = q L^3 / (3 D)``;
    uniform pressure p, ``w = p L^4 / (8 D)``. Half model (symmetry at mid-chord).
    """
    e, t, nu, span = 70e9, 0.004, 0.3, 0.5
    d = _rigidity(e, t, nu)
    x = np.linspace(0.0, 10 * span, 21)
    y = np.linspace(0.0, span, 5)
    kw = dict(youngs_modulus=e, thickness=t, nu=nu, symmetric=True)
    u = P.cantilever_plate_deflection(x, y, P.tip_line_load(x, y, 100.0), **kw)
    assert float(u[-1, 0, 0]) == pytest.approx(100.0 * span**3 / (3 * d), rel=1e-6)
    load, _ = P.chordwise_pressure_load(x, y, _unit_pressure)
    u = P.cantilever_plate_deflection(x, y, 2e3 * load, **kw)
    assert float(u[-1, 0, 0]) == pytest.approx(2e3 * span**4 / (8 * d), rel=1e-6)


def test_narrow_strip_is_a_beam():
    """A narrow strip (span 20 chords) under a tip line load is a beam with ``EI = E t^3 / 12``.

    With ``nu = 0`` the plate solution is the beam's exactly; with ``nu = 0.3``
    the clamp suppresses anticlastic curvature only near the root, and the tip
    deflection stays within 1 % of the free-anticlastic beam (about 0.5 % stiffer),
    far from the plane-strain value (9 % stiffer).
    """
    e, t, chord, span, q = 1.0, 0.05, 1.0, 20.0, 1.0
    x = np.linspace(-chord / 2, chord / 2, 5)
    y = np.linspace(0.0, span, 41)
    beam = q * chord * span**3 / (3 * e * chord * t**3 / 12)
    load = P.tip_line_load(x, y, q)
    w0 = P.cantilever_plate_deflection(x, y, load, youngs_modulus=e, thickness=t, nu=0.0)
    np.testing.assert_allclose(np.asarray(w0[-1, :, 0]), beam, rtol=1e-6)
    w3 = P.cantilever_plate_deflection(x, y, load, youngs_modulus=e, thickness=t, nu=0.3)
    err = float(jnp.mean(w3[-1, :, 0])) / beam - 1.0
    assert -0.01 < err < 0.0


def test_mesh_convergence_beam_compliance():
    """Compliance of a wide cantilever under uniform pressure, ``p^2 L^5 / (20 D)`` per unit width.

    Cubic Hermite elements: the energy error falls as ``h^4`` (nodal values are
    exact in 1-D, so the compliance is the measure that shows convergence).
    """
    nu, span = 0.3, 1.0
    d = _rigidity(1.0, 1.0, nu)
    errors = []
    xw = np.linspace(0.0, 8.0, 9)  # half of a plate 16 spans wide
    for ny in (1, 2, 4):
        y = np.linspace(0.0, span, ny + 1)
        load, _ = P.chordwise_pressure_load(xw, y, _unit_pressure)
        u = P.cantilever_plate_deflection(
            xw, y, load, youngs_modulus=1.0, thickness=1.0, nu=nu, symmetric=True
        )
        w = np.asarray(u[:, 0, 0])  # mid-chord line, plane strain there
        wy = np.asarray(u[:, 0, 2])
        # compliance per unit width of the mid-chord strip: exact integral of the Hermite w(y)
        h = np.diff(y)
        integral = np.sum(h * (w[:-1] + w[1:]) / 2 + h**2 * (wy[:-1] - wy[1:]) / 12)
        errors.append(abs(integral / (span**5 / (20 * d)) - 1.0))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False))
    assert errors[-1] < 1e-3
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(rates > 3.5)


def test_mesh_convergence_camber_stiffness():
    """Short plate (AR = 1, strongly root-affected): the error falls with mesh refinement."""
    ref = P.camber_stiffness(1.0, 0.3, mesh=P.DEFAULT_MESH)  # 16 x 48 elements
    errors = [
        abs(P.camber_stiffness(1.0, 0.3, mesh=m) / ref - 1.0) for m in (P.PlateMesh(4, 6), COARSE)
    ]
    assert errors[0] > 2 * errors[1]
    assert errors[1] < 5e-4


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
@pytest.mark.parametrize("load", P.LOAD_CASES)
def test_long_plate_reaches_saint_venant_interior(nu, load):
    """Far from the root, K_delta is the closed-form Saint-Venant value, within the two limits.

    Edge bimoments: the interior is the free anticlastic surface (TW-K Sec. 10),
    ``K_delta / (E eps^3) = 16/3``; three-point loads: ``(128/3) / (8 + 3 (1 - nu^2))``.
    """
    k = P.camber_stiffness(16.0, nu, mesh=COARSE, load=load)
    assert k == pytest.approx(P.interior_camber_stiffness(nu, load), rel=2e-6)
    lim = P.camber_stiffness_limits(nu, load)
    assert lim["free_anticlastic"] * (1 - 1e-6) <= k <= lim["plane_strain"] * (1 + 1e-6)


def test_converged_value_and_limits():
    """Fig. 3 at nu = 0.3: converged K_delta/(E eps^3) = 16/3, the free-anticlastic limit."""
    lim = P.camber_stiffness_limits(0.3)
    assert lim["free_anticlastic"] == pytest.approx(16 / 3)
    assert lim["plane_strain"] == pytest.approx(16 / (3 * 0.91))
    k = P.converged_camber_stiffness(0.3)
    assert k == pytest.approx(16 / 3, rel=1e-6)
    curve = P.camber_stiffness_curve(np.arange(1.0, 7.0), 0.3, mesh=COARSE)
    assert np.all(np.diff(curve) < 0) and np.all(curve > k)  # from above: the clamp stiffens
    assert curve[0] > lim["plane_strain"]  # a short plate is stiffer than plane strain


def test_half_model_matches_full_plate():
    """The symmetric half model used for K_delta gives the full plate's deflection and fit."""
    x = np.linspace(-1.0, 1.0, 9)
    y = COARSE.y_nodes(1.5)
    kw = dict(youngs_modulus=1.0, thickness=2.0, nu=0.3)
    load, a_force = P.bimoment_load(x, y, "three_point")
    u = P.cantilever_plate_deflection(x, y, load, **kw)
    row = COARSE.half_span_elements
    c0, c1, delta = P.camber_fit(x, u[row, :, 0], u[row, :, 1])
    # c1 vanishes by symmetry; what is left is the solve's round-off, bounded by
    # eps * cond(K) = 2.2e-16 * 5.7e6 = 1.3e-9 for this mesh's assembled stiffness
    # (an asymmetric element or load would give c1 / delta of order 1e-2).
    assert abs(float(c1)) < 1.3e-9 * abs(float(delta))
    full = float(a_force / delta)
    assert full == pytest.approx(P.camber_stiffness(1.5, 0.3, mesh=P.PlateMesh(8, 12),
                                                    load="three_point"), rel=1e-10)  # fmt: skip


def test_camber_stiffness_scales_as_eps_cubed_and_gradients():
    """K_delta / (E eps^3) is independent of b, t, E (linear theory); dK/dt = 3K/t, dK/dE = K/E."""
    mesh = P.PlateMesh(4, 6)
    ref = P.camber_stiffness(2.0, 0.3, mesh=mesh)  # b = 1, t = 2, E = 1 inside
    for b, t, e in [(0.5, 0.002, 70e9), (0.1, 0.01, 3e9), (2.0, 0.05, 200e9)]:
        k = float(P.camber_stiffness_fe(b, t, e, 0.3, 2.0, mesh=mesh))
        assert k / (e * (t / (2 * b)) ** 3) == pytest.approx(ref, rel=1e-9)
    b, t, e = 0.5, 0.002, 70e9
    k = float(P.camber_stiffness_fe(b, t, e, 0.3, 2.0, mesh=mesh))
    dk_dt, dk_de = jax.grad(lambda t, e: P.camber_stiffness_fe(b, t, e, 0.3, 2.0, mesh=mesh),
                            argnums=(0, 1))(t, e)  # fmt: skip
    assert float(dk_dt) == pytest.approx(3 * k / t, rel=1e-8)
    assert float(dk_de) == pytest.approx(k / e, rel=1e-8)
    # the fast dimensional form uses the converged normalised value
    kd = P.camber_stiffness_dimensional(b, t, e, 0.3)
    assert float(kd) == pytest.approx(e * (t / (2 * b)) ** 3 * 16 / 3, rel=1e-6)
    g = jax.grad(lambda t, e, b: P.camber_stiffness_dimensional(b, t, e, 0.3), (0, 1, 2))(t, e, b)
    np.testing.assert_allclose([float(v) for v in g], [3 * kd / t, kd / e, -3 * kd / b], rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="nu"):
        P.camber_stiffness(2.0, 0.5)
    with pytest.raises(ValueError, match="aspect_ratio"):
        P.camber_stiffness_curve([1.0, -2.0], 0.3)
    with pytest.raises(ValueError, match="chord_elements"):
        P.PlateMesh(chord_elements=5)
    with pytest.raises(ValueError, match="load"):
        P.camber_stiffness(2.0, 0.3, load="uniform")


def test_cli_json_and_plot(tmp_path, capsys):
    png = tmp_path / "fig3.png"
    args = ["stiffness", "--nu", "0.3", "--aspect", "1:4:4", "--chord-elements", "8"]
    assert cli_main([*args, "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["nu"] == 0.3 and out["aspect_ratio"] == [1.0, 2.0, 3.0, 4.0]
    assert len(out["stiffness"]) == 4
    assert out["converged"] == pytest.approx(16 / 3, rel=1e-6)
    assert out["limits"] == {"free_anticlastic": pytest.approx(16 / 3),
                             "plane_strain": pytest.approx(16 / (3 * 0.91))}  # fmt: skip
    assert png.stat().st_size > 10_000
    assert cli_main(args) == 0
    assert "converged" in capsys.readouterr().out


@pytest.mark.parametrize(
    "extra, word",
    [
        (["--nu", "0.5"], "--nu"),
        (["--nu", "-1.2"], "--nu"),
        (["--aspect", "4:1:3"], "--aspect"),
        (["--aspect", "1:2"], "--aspect"),
        (["--aspect", "0"], "--aspect"),
        (["--chord-elements", "3"], "--chord-elements"),
    ],
)
def test_cli_bad_input(extra, word, capsys):
    assert cli_main(["stiffness", *extra]) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1
