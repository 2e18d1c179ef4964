"""A typical section with any number of polynomial camber modes.

The deflection (positive down, semi-chords, chord ``x in [-1, 1]``) is

    h(x, t) = zeta + (x - a) alpha + sum_n phi_n(x) delta_n,

with camber modes ``phi_n``: by default ``psi_2 ... psi_{N+1}``, the Legendre
polynomials ``P_n`` scaled to leading coefficient 1 (``psi_2 = x^2 - 1/3``,
the paper's ``Psi``; ``psi_3 = x^3 - 3x/5``; ``psi_4 = x^4 - 6x^2/7 + 3/35``),
or any polynomials of degree ``>= 2`` the user gives. Coordinates
``q = (zeta/b, alpha, delta_2/b, delta_3/b, ...)``, named ``plunge``,
``pitch``, ``camber`` (the first camber mode), ``camber3``, ``camber4``, ...
(the ``n``-th camber mode is ``camber{n+1}``, matching ``psi_{n+1}``).

Structure (per unit mass ``m``, time ``omega_alpha t``):

* mass: for a thin uniform plate ``M_ij = (1/2) int phi_i phi_j dx`` over
  ``phi = (1, x - a, phi_2, ...)``, so ``x_alpha = -a``,
  ``r_alpha^2 = 1/3 + a^2`` and, for the Legendre modes (orthogonal to 1, to
  ``x`` and to each other), ``r_n^2 = 2^(2n) (n!)^4 / ((2n)! ^2 (2n + 1))``:
  ``4/45, 4/175, 64/11025, ...``;
* camber stiffness ``r_n^2 sigma_n^2`` with ``sigma_n = omega_n / omega_alpha``
  (or any symmetric matrix, e.g. a rib's Ritz projection,
  :func:`jaxflutter.structure.rib_camber_matrices`);
* the plunge spring at the elastic axis, on ``h(a) = zeta + sum phi_n(a) delta_n``.

Aerodynamics: :mod:`jaxflutter.aero.thin_airfoil` (closed-form unsteady thin-airfoil
loads of polynomial deformations, one wake channel). With the one mode
``psi_2`` the system equals :class:`~jaxflutter.models.section.Section`'s.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float
from numpy.polynomial import legendre as _legendre
from numpy.polynomial import polynomial as _poly

from .._polynomial import polyval
from .._pytree import register_unchecked_pytree
from ..aero.thin_airfoil import chebyshev_coefficients
from ..system import AeroelasticSystem, mass_is_positive_definite
from .matrices import (
    modal_aero,
    modal_hysteretic_damping,
    modal_mass,
    modal_stiffness,
    modal_viscous_damping,
)
from .section import LIMITS, Limit, _inside, check_range

__all__ = [
    "MAX_CAMBER_MODES",
    "CamberSection",
    "camber_mode_names",
    "camber_line",
    "camber_section",
    "chordwise_shapes",
    "legendre_camber_shapes",
    "mode_deflection",
    "plate_camber_inertia",
    "plate_radius_of_gyration",
]

#: The most camber modes a section takes (degree <= 9: the vortex-lattice check's quadrature).
MAX_CAMBER_MODES = 8

#: Shapes whose Chebyshev coefficients (with 1 and x) have a smallest singular value
#: below this, relative to the largest, count as linearly dependent.
_INDEPENDENCE_TOLERANCE = 1e-8


def legendre_camber_shapes(n_modes: int) -> tuple[tuple[float, ...], ...]:
    """``psi_2 ... psi_{N+1}``: monic Legendre polynomials, power-basis coefficients (ascending).

    Args:
        n_modes: number of camber modes ``N``, in ``[1, MAX_CAMBER_MODES]``.
    """
    _check_mode_count(n_modes)
    shapes = []
    for n in range(2, n_modes + 2):
        power = _legendre.leg2poly(np.eye(n + 1)[n])
        shapes.append(tuple(float(c) for c in power / power[-1]))
    return tuple(shapes)


def camber_mode_names(n_modes: int) -> tuple[str, ...]:
    """``camber, camber3, camber4, ...``: the ``n``-th camber mode is named after ``psi_{n+1}``."""
    return tuple("camber" if i == 0 else f"camber{i + 2}" for i in range(n_modes))


def _check_mode_count(n_modes: Any) -> None:
    if (
        isinstance(n_modes, bool)
        or not isinstance(n_modes, int | np.integer)
        or not 1 <= n_modes <= MAX_CAMBER_MODES
    ):
        raise ValueError(
            f"camber_modes must be an integer in [1, {MAX_CAMBER_MODES}], got {n_modes!r}"
        )


def _normalise_shapes(shapes: Any) -> tuple[tuple[float, ...], ...]:
    """Check user shapes (power-basis coefficients) and return them as nested tuples."""
    if not isinstance(shapes, Sequence) or isinstance(shapes, str) or not shapes:
        raise ValueError("camber_shapes must be a non-empty sequence of polynomial coefficients")
    _check_mode_count(len(shapes))
    out = []
    for i, shape in enumerate(shapes):
        label = f"camber_shapes[{i}]"
        try:
            coefficients = np.asarray(shape, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"{label} must be polynomial coefficients (ascending powers of x/b), "
                f"got {shape!r:.60}"
            ) from None
        if coefficients.ndim != 1 or not np.all(np.isfinite(coefficients)):
            raise ValueError(f"{label} must be a 1-D list of finite coefficients (ascending)")
        coefficients = np.trim_zeros(coefficients, "b")
        degree = coefficients.size - 1
        if degree < 2:
            raise ValueError(
                f"{label} must be a polynomial of degree >= 2 (a camber mode, not plunge or "
                f"pitch), got degree {max(degree, 0)}"
            )
        if degree > MAX_CAMBER_MODES + 1:
            raise ValueError(f"{label} must have degree <= {MAX_CAMBER_MODES + 1}, got {degree}")
        out.append(tuple(float(c) for c in coefficients))
    basis = modal_chebyshev_rows(tuple(out), 0.0)
    singular = np.linalg.svd(basis, compute_uv=False)
    if basis.shape[0] > basis.shape[1] or singular[-1] < _INDEPENDENCE_TOLERANCE * singular[0]:
        raise ValueError(
            "camber_shapes must be linearly independent of each other and of 1 and x "
            "(plunge and pitch); two shapes are equal or dependent"
        )
    return tuple(out)


def _degree(shapes: tuple[tuple[float, ...], ...]) -> int:
    return max(len(s) for s in shapes) - 1


def modal_degree(shapes: tuple[tuple[float, ...], ...]) -> int:
    """Highest polynomial degree of ``(1, x - a, shapes...)`` for the loads (at least 2)."""
    return max(2, _degree(shapes)) if shapes else 2


def modal_chebyshev_rows(shapes: tuple[tuple[float, ...], ...], a: Any) -> Any:
    """Chebyshev coefficients of ``(1, x - a, phi_2, ...)``, ``(..., N + 2, degree + 1)``.

    ``degree`` is :func:`modal_degree`; a batched elastic axis ``a`` gives a batch of rows.
    """
    size = modal_degree(shapes) + 1
    camber = (
        chebyshev_coefficients(np.array([np.pad(s, (0, size - len(s))) for s in shapes]), size)
        if shapes
        else np.zeros((0, size))
    )
    unit = np.eye(size)
    if isinstance(a, float | int):
        pitch = unit[1] - a * unit[0]
        return np.concatenate([unit[:1], pitch[None], camber])
    a = jnp.asarray(a, dtype=float)
    batch = a.shape
    plunge = jnp.broadcast_to(unit[0], batch + (1, size))
    pitch = (unit[1] - a[..., None] * unit[0])[..., None, :]
    return jnp.concatenate([plunge, pitch, jnp.broadcast_to(camber, batch + camber.shape)], axis=-2)


def _integral(power: np.ndarray) -> float:
    """``int_{-1}^{1} p(x) dx`` of power-basis coefficients (Gauss-Legendre, exact to degree 23)."""
    nodes, weights = _legendre.leggauss(12)
    return float(weights @ _poly.polyval(nodes, power))


def plate_camber_inertia(
    shapes: tuple[tuple[float, ...], ...], a: ArrayLike
) -> tuple[Float[Array, "2 m"], Float[Array, "m m"]]:
    """Thin uniform plate: ``(1/2) int phi_n (1, x - a) dx`` and ``(1/2) int phi_i phi_j dx``.

    Args:
        shapes: camber modes, power-basis coefficients (ascending).
        a: elastic axis, semi-chords.

    Returns:
        ``camber_coupling`` ``(2, m)`` (rows: plunge, pitch) and ``camber_inertia`` ``(m, m)``.
    """
    mean = np.array([0.5 * _integral(np.asarray(s)) for s in shapes])
    first = np.array([0.5 * _integral(_poly.polymul([0.0, 1.0], s)) for s in shapes])
    inertia = np.array([[0.5 * _integral(_poly.polymul(si, sj)) for sj in shapes] for si in shapes])
    a = jnp.asarray(a, dtype=float)
    coupling = jnp.stack(
        [jnp.broadcast_to(mean, a.shape + mean.shape), first - a[..., None] * mean]
    )
    coupling = jnp.moveaxis(coupling, 0, -2)
    return coupling, jnp.asarray(inertia)


_FREQUENCY = LIMITS["camber_frequency_ratio"]


@dataclasses.dataclass(frozen=True)
class CamberSection:
    """A typical section with ``N`` polynomial camber modes (one section; ``jax.vmap`` for batches).

    Numeric fields are pytree leaves; ``camber_shapes`` and ``dofs`` are static.
    Build one with :func:`camber_section` (thin-plate defaults, checked).

    Attributes:
        a: elastic axis aft of mid-chord, semi-chords, ``|a| < 1``.
        kappa: inverse mass ratio ``pi rho b^2 / m``, in ``[1e-4, 1e3]``.
        plunge_frequency_ratio: ``omega_zeta / omega_alpha``.
        x_alpha: static unbalance about the elastic axis over ``m b``.
        r_alpha2: pitch inertia about the elastic axis over ``m b^2`` (also the pitch stiffness).
        camber_coupling: ``(2, N)``: ``int phi_n dm / m`` and ``int (x - a) phi_n dm / m``.
        camber_inertia: ``(N, N)``: ``int phi_i phi_j dm / m``.
        camber_stiffness: ``(N, N)``: the camber modes' stiffness over ``m omega_alpha^2``
            (``diag(r_n^2 sigma_n^2)`` for independent modes of frequencies ``sigma_n``).
        damping: ``(N + 2,)``: structural damping ``g`` of plunge, pitch and each camber mode.
        camber_shapes: the modes ``phi_n``, power-basis coefficients in ``x/b`` (ascending).
        dofs: active coordinates, a sub-tuple of :attr:`all_dofs` (all by default).
    """

    a: ArrayLike
    kappa: ArrayLike
    plunge_frequency_ratio: ArrayLike
    x_alpha: ArrayLike
    r_alpha2: ArrayLike
    camber_coupling: Float[Array, "2 m"]
    camber_inertia: Float[Array, "m m"]
    camber_stiffness: Float[Array, "m m"]
    damping: Float[Array, " n"]
    camber_shapes: tuple[tuple[float, ...], ...] = dataclasses.field(
        default=(), metadata=dict(static=True)
    )
    dofs: tuple[str, ...] = dataclasses.field(default=(), metadata=dict(static=True))

    def __post_init__(self) -> None:
        object.__setattr__(self, "camber_shapes", _normalise_shapes(self.camber_shapes))
        object.__setattr__(self, "dofs", self._parse_dofs(self.dofs))
        self.validate()

    # ---- names -------------------------------------------------------------------------

    @property
    def n_camber_modes(self) -> int:
        return len(self.camber_shapes)

    @property
    def all_dofs(self) -> tuple[str, ...]:
        """``(plunge, pitch, camber, camber3, ...)``: every coordinate the section has."""
        return ("plunge", "pitch") + camber_mode_names(self.n_camber_modes)

    def _parse_dofs(self, dofs: str | Sequence[str]) -> tuple[str, ...]:
        every = self.all_dofs
        if not dofs:
            return every
        names = [d.strip() for d in (dofs.split(",") if isinstance(dofs, str) else dofs)]
        names = [d for d in names if d]
        for d in names:
            if d not in every:
                raise ValueError(f"dofs: unknown dof {d!r}; allowed: {', '.join(every)}")
        if not names:
            raise ValueError(f"dofs must name at least one of {', '.join(every)}")
        return tuple(d for d in every if d in names)

    @property
    def indices(self) -> tuple[int, ...]:
        every = self.all_dofs
        return tuple(every.index(d) for d in self.dofs)

    @property
    def n_dof(self) -> int:
        return len(self.dofs)

    @property
    def dof_names(self) -> tuple[str, ...]:
        return self.dofs

    @property
    def reference_dof(self) -> int | None:
        """The first active camber mode (modes are normalised on it), or ``None``."""
        for i, d in enumerate(self.dofs):
            if d.startswith("camber"):
                return i
        return None

    def has(self, dof: str) -> bool:
        return dof in self.dofs

    @property
    def camber_frequency_ratios(self) -> Float[Array, " m"]:
        """Each camber mode's own frequency ``sqrt(K_nn / M_nn)`` over ``omega_alpha``."""
        k = jnp.diagonal(jnp.asarray(self.camber_stiffness, dtype=float), axis1=-2, axis2=-1)
        m = jnp.diagonal(jnp.asarray(self.camber_inertia, dtype=float), axis1=-2, axis2=-1)
        return jnp.sqrt(jnp.maximum(k, 0.0) / m)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return jnp.broadcast_shapes(
            jnp.shape(self.a),
            jnp.shape(self.kappa),
            jnp.shape(self.plunge_frequency_ratio),
            jnp.shape(self.x_alpha),
            jnp.shape(self.r_alpha2),
            jnp.shape(self.camber_coupling)[:-2],
            jnp.shape(self.camber_inertia)[:-2],
            jnp.shape(self.camber_stiffness)[:-2],
            jnp.shape(self.damping)[:-1],
        )

    def broadcast(self) -> CamberSection:
        """Every numeric field as a float array with the full batch axes, ready for ``jax.vmap``."""
        batch = self.batch_shape
        core = dict(camber_coupling=2, camber_inertia=2, camber_stiffness=2, damping=1)
        changes = {}
        for field in dataclasses.fields(self):
            if field.metadata.get("static", False):
                continue
            value = jnp.asarray(getattr(self, field.name), dtype=float)
            tail = value.shape[value.ndim - core.get(field.name, 0) :]
            changes[field.name] = jnp.broadcast_to(value, batch + tail)
        out = object.__new__(type(self))
        for field in dataclasses.fields(self):
            object.__setattr__(out, field.name, changes.get(field.name, getattr(self, field.name)))
        return out

    def replace(self, **changes: Any) -> CamberSection:
        """A copy with some fields changed, checked like a new one."""
        return dataclasses.replace(self, **changes)

    # ---- checks ------------------------------------------------------------------------

    def _ranges(self, xp) -> list[tuple[str, Any, Any]]:
        """``(label, ok, value)`` for every range that applies (``xp``: numpy or jax.numpy)."""
        wd = self.camber_frequency_ratios
        checks = [
            (LIMITS["a"], self.a),
            (LIMITS["kappa"], self.kappa),
            (Limit("damping", 0.0, 1.0, high_open=True), self.damping),
        ]
        if self.has("plunge"):
            checks.append((LIMITS["plunge_frequency_ratio"], self.plunge_frequency_ratio))
        if self.has("pitch"):
            checks.append((LIMITS["r_alpha2"], self.r_alpha2))
        out = []
        for limit, value in checks:
            v = xp.asarray(value, dtype=float)
            out.append((f"{limit.label} must be in {limit.text()}", _inside(limit, v, xp), v))
        active_camber = [i for i, d in enumerate(self.all_dofs[2:]) if d in self.dofs]
        if active_camber:
            v = xp.asarray(wd)[..., np.array(active_camber)]
            out.append(
                (
                    f"camber_frequency_ratios (wd) must be in {_FREQUENCY.text()}",
                    _inside(_FREQUENCY, v, xp),
                    v,
                )
            )
        return out

    def _active_mass(self) -> Array:
        return _select(self._full_mass(), self.indices)

    def _full_mass(self) -> Array:
        return modal_mass(self.x_alpha, self.r_alpha2, self.camber_coupling, self.camber_inertia)

    def validate(self) -> CamberSection:
        """Check concrete values (ranges, shapes, a positive-definite mass); return ``self``.

        Raises:
            ValueError: naming the first offending field and its allowed range.
        """
        n = self.n_camber_modes
        for name, shape in (
            ("camber_coupling", (2, n)),
            ("camber_inertia", (n, n)),
            ("camber_stiffness", (n, n)),
            ("damping", (n + 2,)),
        ):
            got = tuple(jnp.shape(getattr(self, name)))
            if got[len(got) - len(shape) :] != shape:
                raise ValueError(
                    f"{name}: expected trailing shape {shape} for {n} camber modes, got {got}"
                )
        leaves = jax.tree_util.tree_leaves(self)
        if any(isinstance(x, jax.core.Tracer) for x in leaves):
            return self
        for name in ("a", "kappa", "plunge_frequency_ratio", "x_alpha", "r_alpha2"):
            check_range(name, getattr(self, name))
        for name in ("camber_coupling", "camber_inertia", "camber_stiffness", "damping"):
            if not np.all(np.isfinite(np.asarray(getattr(self, name), dtype=float))):
                raise ValueError(f"{name}: every entry must be finite")
        for name in ("camber_inertia", "camber_stiffness"):
            v = np.asarray(getattr(self, name), dtype=float)
            if np.max(np.abs(v - np.swapaxes(v, -1, -2)), initial=0.0) > 1e-12 * max(
                float(np.max(np.abs(v))), 1e-300
            ):
                raise ValueError(f"{name}: must be symmetric")
        if not np.all(np.asarray(mass_is_positive_definite(self._active_mass()))):
            raise ValueError(
                "x_alpha, r_alpha2, camber_inertia, camber_coupling: the mass matrix must be "
                "positive definite"
            )
        for message, ok, value in self._ranges(np):
            if not np.all(ok):
                bad = np.asarray(value)[~np.asarray(ok)] if np.ndim(value) else value
                raise ValueError(f"{message}, got {float(np.ravel(bad)[0]):g}")
        return self

    def valid_mask(self) -> Bool[Array, ...]:
        """Traced validity: every range and a positive-definite mass, of :attr:`batch_shape`."""
        ok = mass_is_positive_definite(self._active_mass())
        for _, inside, _ in self._ranges(jnp):
            while jnp.ndim(inside) > len(self.batch_shape):
                inside = jnp.all(inside, axis=-1)
            ok = ok & inside
        for name in ("camber_coupling", "camber_inertia", "camber_stiffness"):
            ok = ok & jnp.all(jnp.isfinite(jnp.asarray(getattr(self, name))), axis=(-2, -1))
        return jnp.broadcast_to(ok, self.batch_shape)

    # ---- the system --------------------------------------------------------------------

    def to_system(self) -> AeroelasticSystem:
        """The generic system (one wake, time ``1/omega_alpha``, ``U = V/(b omega_alpha)``)."""
        s = self
        full_mass = s._full_mass()
        wz2 = jnp.asarray(s.plunge_frequency_ratio, dtype=float) ** 2 if s.has("plunge") else 0.0
        at_axis = jnp.stack([polyval(shape, s.a) for shape in s.camber_shapes], axis=-1)
        stiffness = modal_stiffness(wz2, s.r_alpha2, at_axis, s.camber_stiffness)
        batch = s.batch_shape
        frequencies = jnp.concatenate(
            [
                jnp.broadcast_to(jnp.asarray(s.plunge_frequency_ratio, dtype=float), batch)[
                    ..., None
                ],
                jnp.ones(batch + (1,)),
                jnp.broadcast_to(s.camber_frequency_ratios, batch + (s.n_camber_modes,)),
            ],
            axis=-1,
        )
        aero = modal_aero(
            s.kappa, modal_chebyshev_rows(s.camber_shapes, s.a), modal_degree(s.camber_shapes)
        )
        idx = s.indices
        mass = _select(full_mass, idx)
        stiffness = _select(stiffness, idx)
        frequencies = frequencies[..., np.array(idx)]
        damping = jnp.asarray(s.damping, dtype=float)[..., np.array(idx)]
        circulation = aero.circulation[..., np.array(idx)]
        return AeroelasticSystem(
            mass=mass,
            stiffness=stiffness,
            viscous_damping=modal_viscous_damping(damping, frequencies, mass),
            hysteretic_damping=modal_hysteretic_damping(damping, stiffness),
            apparent_mass=_select(aero.apparent_mass, idx),
            aero_damping=_select(aero.damping, idx),
            aero_stiffness=_select(aero.stiffness, idx),
            circulation=circulation[..., None],
            downwash_rate=aero.downwash_rate[..., np.array(idx)][..., None, :],
            downwash_displacement=aero.downwash_displacement[..., np.array(idx)][..., None, :],
            wake_scale=jnp.ones(jnp.shape(circulation)[:-1] + (1,)),
            dof_frequencies=frequencies,
            dof_names=s.dofs,
            reference_dof=s.reference_dof,
        )


register_unchecked_pytree(CamberSection)


def _select(matrix: Array, idx: tuple[int, ...]) -> Array:
    index = np.array(idx)
    return matrix[..., index, :][..., index]


def camber_section(
    a: ArrayLike,
    kappa: ArrayLike,
    plunge_frequency_ratio: ArrayLike = 1.0,
    camber_frequency_ratios: ArrayLike | Sequence[float] = (1.0,),
    *,
    camber_modes: int | None = None,
    camber_shapes: Sequence[Sequence[float]] | None = None,
    dofs: str | Sequence[str] | None = None,
    structural_damping: ArrayLike = 0.0,
    x_alpha: ArrayLike | None = None,
    r_alpha2: ArrayLike | None = None,
    camber_inertia: ArrayLike | None = None,
    camber_radii: ArrayLike | None = None,
    camber_coupling: ArrayLike | None = None,
    camber_stiffness: ArrayLike | None = None,
) -> CamberSection:
    """A thin uniform plate with ``N`` camber modes (Legendre ``psi_2 ...`` unless shapes given).

    Args:
        a: elastic axis aft of mid-chord, semi-chords, ``|a| < 1``.
        kappa: inverse mass ratio, in ``[1e-4, 1e3]``.
        plunge_frequency_ratio: ``omega_zeta / omega_alpha``, in ``[1e-2, 1e2]``.
        camber_frequency_ratios: ``sigma_n = omega_n / omega_alpha``, one per camber mode
            (a scalar is used for every mode), each in ``[1e-2, 1e2]``.
        camber_modes: ``N``, in ``[1, 8]``; default: the number of frequency ratios
            (or of shapes).
        camber_shapes: polynomials of degree ``>= 2`` in ``x/b`` (ascending coefficients),
            linearly independent; default ``psi_2 .. psi_{N+1}``.
        dofs: active coordinates (e.g. ``"pitch,camber,camber3"``); default all.
        structural_damping: hysteretic ``g_s`` of every dof, in ``[0, 1)``.
        x_alpha, r_alpha2: overrides of the plate values ``-a`` and ``1/3 + a^2``.
        camber_inertia, camber_coupling: overrides of the plate's ``(N, N)`` and ``(2, N)``.
        camber_radii: ``r_n^2``, one per mode: the diagonal of the camber inertia (the
            plate's, or ``camber_inertia``), its off-diagonal entries kept.
        camber_stiffness: ``(N, N)`` override of ``diag(r_n^2 sigma_n^2)``.

    Raises:
        ValueError: naming the parameter and its allowed range; a frequency list whose
            length differs from the number of modes; bad shapes.
    """
    ratios = (
        np.atleast_1d(np.asarray(camber_frequency_ratios, dtype=float))
        if _concrete(camber_frequency_ratios)
        else jnp.atleast_1d(jnp.asarray(camber_frequency_ratios, dtype=float))
    )
    if camber_shapes is None:
        n = camber_modes if camber_modes is not None else ratios.shape[0]
        _check_mode_count(n)
        shapes = legendre_camber_shapes(int(n))
    else:
        shapes = _normalise_shapes(camber_shapes)
        n = len(shapes)
        if camber_modes is not None and camber_modes != n:
            raise ValueError(
                f"camber_modes ({camber_modes}) differs from the number of camber_shapes ({n})"
            )
    if np.ndim(camber_frequency_ratios) == 0 and n > 1:
        ratios = jnp.broadcast_to(ratios, (n,))
    if ratios.shape[-1] != n:
        raise ValueError(
            f"camber_frequency_ratios (wd) needs one value per camber mode: {n} "
            f"(camber_modes), got {ratios.shape[-1]}"
        )
    if _concrete(ratios):
        check_range(
            "camber_frequency_ratios (wd)", ratios, 1e-2, 1e2, low_open=False, high_open=False
        )
    check_range("structural_damping (gs)", structural_damping, 0.0, 1.0, low_open=False)
    check_range("a", a, -1.0, 1.0)
    a_arr = jnp.asarray(a, dtype=float)
    plate_coupling, plate_inertia = plate_camber_inertia(shapes, a_arr)
    inertia = plate_inertia if camber_inertia is None else jnp.asarray(camber_inertia, dtype=float)
    if camber_radii is not None:
        radii = jnp.broadcast_to(jnp.asarray(camber_radii, dtype=float), (n,))
        inertia = inertia + jnp.diag(radii - jnp.diagonal(inertia))
    if camber_stiffness is None:
        own = jnp.diagonal(inertia, axis1=-2, axis2=-1) * jnp.asarray(ratios) ** 2
        stiffness = own[..., :, None] * jnp.eye(n)
    else:
        stiffness = jnp.asarray(camber_stiffness, dtype=float)
    g = jnp.asarray(structural_damping, dtype=float)[..., None] * jnp.ones(n + 2)
    return CamberSection(
        a=a,
        kappa=kappa,
        plunge_frequency_ratio=plunge_frequency_ratio,
        x_alpha=-a_arr if x_alpha is None else x_alpha,
        r_alpha2=1.0 / 3.0 + a_arr * a_arr if r_alpha2 is None else r_alpha2,
        camber_coupling=plate_coupling
        if camber_coupling is None
        else jnp.asarray(camber_coupling, dtype=float),
        camber_inertia=inertia,
        camber_stiffness=stiffness,
        damping=g,
        camber_shapes=shapes,
        dofs=dofs or (),
    )


def chordwise_shapes(model: Any) -> tuple[tuple[float, ...], ...]:
    """Each active coordinate's deflection shape ``h/q`` as power-basis coefficients in ``x/b``.

    Plunge ``1``, pitch ``x - a``, the camber modes their polynomials; for the paper's
    :class:`~jaxflutter.models.section.Section` (one section) and a :class:`CamberSection`.

    Raises:
        TypeError: a model with no chordwise shapes (a bare system).
    """
    if isinstance(model, CamberSection):
        camber = dict(
            zip(camber_mode_names(model.n_camber_modes), model.camber_shapes, strict=True)
        )
    elif hasattr(model, "camber_frequency_ratio") and hasattr(model, "dofs"):
        camber = {"camber": (-1.0 / 3.0, 0.0, 1.0)}
    else:
        raise TypeError(f"{type(model).__name__} has no chordwise mode shapes")
    a = float(model.a)
    every = {"plunge": (1.0,), "pitch": (-a, 1.0), **camber}
    return tuple(every[d] for d in model.dof_names)


def camber_line(model: Any, q: ArrayLike, x: ArrayLike) -> Array:
    """Deflection of the chord ``h(x)/b = sum_j q_j phi_j(x)``, positive down (MODEL.md).

    ``phi`` are the model's :func:`chordwise_shapes` (``1``, ``x - a``, the camber
    modes); inactive dofs contribute nothing.

    Args:
        model: one :class:`~jaxflutter.models.section.Section` or :class:`CamberSection`.
        q: generalised coordinates of the active dofs, shape ``(..., n_dof)`` (real, or
            complex for a mode shape).
        x: chordwise positions in semi-chords from mid-chord (``-1`` leading edge, ``+1``
            trailing edge), shape ``(n_x,)``.

    Returns:
        ``h / b``, shape ``(..., n_x)``.
    """
    x = jnp.asarray(x, dtype=float)
    basis = jnp.stack([polyval(s, x) for s in chordwise_shapes(model)], axis=0)
    return jnp.asarray(q) @ basis


def mode_deflection(
    model: Any,
    eigenvector: ArrayLike,
    x: ArrayLike,
    phase: ArrayLike,
    *,
    amplitude: float = 0.1,
) -> Float[Array, "n_phase n_x"]:
    """Chord deflection of a complex mode over its cycle: ``h(x, phase) = Re(v e^{i phase})``.

    Scaled so that the largest ``|h|/b`` over the chord and the cycle is ``amplitude``.

    Args:
        model: one section.
        eigenvector: complex mode over the active dofs, shape ``(n_dof,)``
            (e.g. :attr:`FlutterResult.eigenvector`).
        x: chordwise positions in semi-chords, shape ``(n_x,)``.
        phase: phases in rad, shape ``(n_phase,)``.
        amplitude: peak ``|h|/b`` after scaling (> 0).

    Returns:
        ``h / b``, shape ``(n_phase, n_x)``.
    """
    check_range("amplitude", amplitude, 0.0)
    shape = camber_line(model, jnp.asarray(eigenvector, dtype=complex), x)
    peak = jnp.max(jnp.abs(shape))
    shape = shape * (amplitude / jnp.where(peak > 0, peak, 1.0))
    rotation = jnp.exp(1j * jnp.asarray(phase, dtype=float))[..., None]
    return jnp.real(shape * rotation)


def _concrete(value: Any) -> bool:
    return not any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(value))


def plate_radius_of_gyration(n: int) -> float:
    """``r_n^2 = (1/2) int psi_n^2 dx`` of the monic Legendre mode ``psi_n`` (closed form)."""
    return 2.0 ** (2 * n) * math.factorial(n) ** 4 / (math.factorial(2 * n) ** 2 * (2 * n + 1))
