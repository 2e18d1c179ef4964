"""The typical section: an immutable pytree of non-dimensional parameters.

Conventions (``../shared/MODEL.md``): generalised coordinates
``q = [zeta/b, alpha, delta/b]`` (plunge positive down, pitch nose up, camber
``Psi(x) = (x/b)^2 - 1/3``), time scaled by the reference frequency
``omega_alpha`` and speeds ``U = V / (b omega_alpha)``. With camber alone, set
``camber_frequency_ratio = 1`` and speeds become ``V / (b omega_delta)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
from jaxtyping import ArrayLike

DOF_NAMES: tuple[str, ...] = ("plunge", "pitch", "camber")


def _is_concrete(x: Any) -> bool:
    return not isinstance(x, jax.core.Tracer)


def check_range(
    name: str,
    value: Any,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = True,
    high_open: bool = True,
) -> None:
    """Raise ``ValueError`` naming ``name`` if a concrete ``value`` is outside the range.

    Traced values are not checked (their values are unknown under ``jit``).
    Arrays are checked elementwise; NaN and infinity are always rejected.
    """
    if not _is_concrete(value):
        return
    import numpy as np

    v = np.asarray(value, dtype=float)
    lo_s = "(" if low_open else "["
    hi_s = ")" if high_open else "]"
    allowed = f"{lo_s}{low:g}, {high:g}{hi_s}"
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a finite number in {allowed}, got {value!r}")
    bad_low = v <= low if low_open else v < low
    bad_high = v >= high if high_open else v > high
    if np.any(bad_low | bad_high):
        shown = v.item() if v.ndim == 0 else v[bad_low | bad_high].ravel()[0]
        raise ValueError(f"{name} must be in {allowed}, got {shown:g}")


def parse_dofs(dofs: str | Sequence[str]) -> tuple[str, ...]:
    """Normalise a dof selection (``"plunge,camber"`` or a sequence) to canonical order."""
    names = [d.strip() for d in dofs.split(",")] if isinstance(dofs, str) else list(dofs)
    names = [d for d in names if d]
    if not names:
        raise ValueError(f"dofs must name at least one of {', '.join(DOF_NAMES)}; got none")
    for d in names:
        if d not in DOF_NAMES:
            raise ValueError(f"dofs: unknown dof {d!r}; allowed: {', '.join(DOF_NAMES)}")
    if len(set(names)) != len(names):
        raise ValueError(f"dofs: each dof may appear once, got {','.join(names)}")
    return tuple(d for d in DOF_NAMES if d in names)


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Section:
    """Non-dimensional typical section with plunge, pitch and camber freedoms.

    Every numeric field is a pytree leaf (a float or an array that broadcasts
    with the others, so a batch of sections is one ``Section`` of arrays); the
    active degrees of freedom ``dofs`` are static metadata.

    Attributes:
        a: elastic-axis position aft of mid-chord, in semi-chords, ``|a| < 1``.
        kappa: inverse mass ratio ``pi rho_inf b^2 / m``, > 0.
        plunge_frequency_ratio: ``omega_zeta / omega_alpha`` (> 0 when plunge is active).
        camber_frequency_ratio: ``omega_delta / omega_alpha`` (> 0 when camber is active).
        x_alpha: static unbalance ``S_alpha / (m b)`` about the elastic axis.
        r_alpha2: ``I_alpha / (m b^2)`` about the elastic axis, > 0.
        r_delta2: ``I_delta / m`` (camber inertia, ``int Psi^2 dm / m``), > 0.
        x_delta: plunge-camber inertial coupling ``int Psi dm / m`` (0 for a uniform plate).
        r_alpha_delta: pitch-camber inertial coupling ``int (x/b - a) Psi dm / m``.
        damping_plunge, damping_pitch, damping_camber: structural damping ``g`` per dof.
        dofs: active degrees of freedom, a sub-tuple of ``("plunge", "pitch", "camber")``.
    """

    a: ArrayLike
    kappa: ArrayLike
    plunge_frequency_ratio: ArrayLike = 1.0
    camber_frequency_ratio: ArrayLike = 1.0
    x_alpha: ArrayLike = 0.0
    r_alpha2: ArrayLike = 1.0 / 3.0
    r_delta2: ArrayLike = 4.0 / 45.0
    x_delta: ArrayLike = 0.0
    r_alpha_delta: ArrayLike = 0.0
    damping_plunge: ArrayLike = 0.0
    damping_pitch: ArrayLike = 0.0
    damping_camber: ArrayLike = 0.0
    dofs: tuple[str, ...] = dataclasses.field(default=DOF_NAMES, metadata=dict(static=True))

    def __post_init__(self) -> None:
        object.__setattr__(self, "dofs", parse_dofs(self.dofs))

    @property
    def indices(self) -> tuple[int, ...]:
        """Indices of the active dofs in ``(plunge, pitch, camber)``."""
        return tuple(DOF_NAMES.index(d) for d in self.dofs)

    @property
    def n_dof(self) -> int:
        return len(self.dofs)

    def has(self, dof: str) -> bool:
        return dof in self.dofs

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Common broadcast shape of the numeric fields (``()`` for one section)."""
        return jnp.broadcast_shapes(*(jnp.shape(x) for x in jax.tree_util.tree_leaves(self)))

    def broadcast(self) -> Section:
        """Every numeric field as a float array of :attr:`batch_shape`, ready for ``jax.vmap``."""
        shape = self.batch_shape
        return jax.tree_util.tree_map(
            lambda x: jnp.broadcast_to(jnp.asarray(x, float), shape), self
        )

    def replace(self, **changes: Any) -> Section:
        """A copy with some fields changed (the dataclass is frozen)."""
        return dataclasses.replace(self, **changes)

    def validate(self) -> Section:
        """Check concrete fields against their physical ranges; return ``self``.

        Raises:
            ValueError: naming the first parameter out of range and the allowed range.
        """
        check_range("a", self.a, -1.0, 1.0)
        check_range("kappa", self.kappa, 0.0)
        if self.has("plunge"):
            check_range("plunge_frequency_ratio (wz)", self.plunge_frequency_ratio, 0.0)
        if self.has("camber"):
            check_range("camber_frequency_ratio (wd)", self.camber_frequency_ratio, 0.0)
            check_range("r_delta2", self.r_delta2, 0.0)
        if self.has("pitch"):
            check_range("r_alpha2", self.r_alpha2, 0.0)
        check_range("x_alpha", self.x_alpha)
        check_range("x_delta", self.x_delta)
        check_range("r_alpha_delta", self.r_alpha_delta)
        for name in ("damping_plunge", "damping_pitch", "damping_camber"):
            check_range(name, getattr(self, name), 0.0, 1.0, low_open=False)
        return self


def valid_mask(section: Section) -> jax.Array:
    """Traced validity of every lane of a (batched) section: a boolean array of its batch shape.

    The same ranges as :meth:`Section.validate`, plus a positive-definite mass
    matrix over the active dofs, as ``jnp`` comparisons, so that a solver
    under ``jit``/``vmap`` can give an invalid lane its own status
    (``Status.INVALID_INPUT``) instead of a plausible number. NaN compares
    False, so a NaN lane is invalid too.
    """
    s = section

    def inside(x, low=-jnp.inf, high=jnp.inf):
        x = jnp.asarray(x, dtype=float)
        return jnp.isfinite(x) & (x > low) & (x < high)

    ok = inside(s.a, -1.0, 1.0) & inside(s.kappa, 0.0)
    if s.has("plunge"):
        ok = ok & inside(s.plunge_frequency_ratio, 0.0)
    if s.has("camber"):
        ok = ok & inside(s.camber_frequency_ratio, 0.0) & inside(s.r_delta2, 0.0)
    if s.has("pitch"):
        ok = ok & inside(s.r_alpha2, 0.0)
    for name in ("x_alpha", "x_delta", "r_alpha_delta"):
        ok = ok & inside(getattr(s, name))
    for name in ("damping_plunge", "damping_pitch", "damping_camber"):
        g = jnp.asarray(getattr(s, name), dtype=float)
        ok = ok & jnp.isfinite(g) & (g >= 0.0) & (g < 1.0)
    # Positive-definite mass: leading principal minors of the active block.
    full = [
        [1.0, s.x_alpha, s.x_delta],
        [s.x_alpha, s.r_alpha2, s.r_alpha_delta],
        [s.x_delta, s.r_alpha_delta, s.r_delta2],
    ]
    idx = s.indices
    m = [[jnp.asarray(full[i][j], dtype=float) for j in idx] for i in idx]
    n = len(idx)
    minors = [m[0][0]]
    if n >= 2:
        minors.append(m[0][0] * m[1][1] - m[0][1] * m[1][0])
    if n == 3:
        minors.append(
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        )
    for minor in minors:
        ok = ok & (minor > 0.0)
    return jnp.broadcast_to(ok, s.batch_shape)


def thin_plate_section(
    a: ArrayLike,
    kappa: ArrayLike,
    plunge_frequency_ratio: ArrayLike = 1.0,
    camber_frequency_ratio: ArrayLike = 1.0,
    *,
    dofs: str | Sequence[str] = DOF_NAMES,
    structural_damping: ArrayLike = 0.0,
    x_alpha: ArrayLike | None = None,
    r_alpha2: ArrayLike | None = None,
    r_delta2: ArrayLike | None = None,
) -> Section:
    """A thin homogeneous plate: ``x_alpha = -a``, ``r_alpha^2 = 1/3 + a^2``, ``r_delta^2 = 4/45``.

    Args:
        a: elastic axis aft of mid-chord in semi-chords, ``|a| < 1``.
        kappa: inverse mass ratio, > 0.
        plunge_frequency_ratio: ``omega_zeta / omega_alpha``.
        camber_frequency_ratio: ``omega_delta / omega_alpha``.
        dofs: active dofs, e.g. ``"plunge,pitch,camber"``.
        structural_damping: hysteretic ``g_s`` applied to every dof.
        x_alpha, r_alpha2, r_delta2: overrides of the plate values.

    Returns:
        A validated :class:`Section` (fields broadcast, so arrays give a batch).
    """
    check_range("structural_damping (gs)", structural_damping, 0.0, 1.0, low_open=False)
    # Keep a concrete scalar concrete (no device round trip for plain floats).
    a_arr: Any = a if _is_concrete(a) and jnp.ndim(a) == 0 else jnp.asarray(a)
    sec = Section(
        a=a,
        kappa=kappa,
        plunge_frequency_ratio=plunge_frequency_ratio,
        camber_frequency_ratio=camber_frequency_ratio,
        x_alpha=-a_arr if x_alpha is None else x_alpha,
        r_alpha2=1.0 / 3.0 + a_arr * a_arr if r_alpha2 is None else r_alpha2,
        r_delta2=4.0 / 45.0 if r_delta2 is None else r_delta2,
        damping_plunge=structural_damping,
        damping_pitch=structural_damping,
        damping_camber=structural_damping,
        dofs=parse_dofs(dofs),
    )
    return sec.validate()
