"""The generic linear aeroelastic system: what every solver takes.

A model (the typical section, later a wing) builds one
:class:`AeroelasticSystem`; the solvers (state space, certified crossing,
V-g, p-k, divergence, time domain) see only this. Non-dimensional equations
of motion (time ``tau``, speed ``U``, ``' = d/dtau``; a section uses
``tau = omega_alpha t`` and ``U = V / (b omega_alpha)``):

    (M + M_a) q'' + (D_s + U B_a) q' + (K + U^2 K_a) q = U F C[w],
    w = D q' + U E q,

with ``n`` generalised coordinates ``q`` and ``c`` wake channels ``w``
(one per lifting surface or strip; the section has one). Channel ``j``'s
circulatory response is the wake operator at its own reduced frequency
``k s_j``, ``s_j`` its semi-chord over the reference one (:attr:`wake_scale`),
so in the state space its lag poles are ``b_l U / s_j``. In the frequency
domain (``q = q_hat e^{i omega tau}``, ``k = omega / U``) the aerodynamic
force is ``U^2 Q(k) q_hat``,

    Q(k) = k^2 M_a - i k B_a - K_a + F diag(C(k s)) (i k D + E).

Structural damping is carried twice, as each method needs it: a viscous
``D_s`` for the time domain and state space, and a hysteretic ``G`` (the
complex stiffness ``K + i G``) for the frequency-domain methods.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Complex, Float

from ._pytree import register_unchecked_pytree

#: ``det(M) >= MASS_MARGIN prod(diag M)`` for a system's mass matrix to count as positive definite.
SYSTEM_MASS_MARGIN = 1e-12


@dataclasses.dataclass(frozen=True)
class AeroelasticSystem:
    """One linear aeroelastic system (or a batch of them: leading axes on every array).

    Attributes:
        mass: structural mass ``M``, ``(n, n)``, symmetric positive definite.
        stiffness: structural stiffness ``K``, ``(n, n)``, symmetric.
        viscous_damping: structural damping ``D_s`` of the time domain, ``(n, n)``.
        hysteretic_damping: ``G`` of the complex stiffness ``K + i G`` (frequency
            domain), ``(n, n)``.
        apparent_mass: ``M_a`` (coefficient of ``U^0 q''`` in the aerodynamic force, sign
            as in the equations above), ``(n, n)``.
        aero_damping: ``B_a`` (coefficient of ``U q'``), ``(n, n)``.
        aero_stiffness: ``K_a`` (coefficient of ``U^2 q``), ``(n, n)``.
        circulation: ``F``, the output map of the wake channels, ``(n, c)``.
        downwash_rate: ``D``, the input map of ``q'``, ``(c, n)``.
        downwash_displacement: ``E``, the input map of ``U q``, ``(c, n)``.
        wake_scale: ``s``, each channel's semi-chord over the reference, ``(c,)``, > 0.
        dof_frequencies: each coordinate's own (uncoupled) frequency, ``(n,)``,
            > 0, in the system's time unit: V-g and p-k label a mode by the
            coordinate it is dominated by and nearest in frequency to, and
            their lowest sets the :attr:`frequency_scale`.
        dof_names: name of each coordinate (static).
        reference_dof: index of the coordinate modes are normalised on
            (``None``: the largest component), static.
    """

    mass: Float[Array, "... n n"]
    stiffness: Float[Array, "... n n"]
    viscous_damping: Float[Array, "... n n"]
    hysteretic_damping: Float[Array, "... n n"]
    apparent_mass: Float[Array, "... n n"]
    aero_damping: Float[Array, "... n n"]
    aero_stiffness: Float[Array, "... n n"]
    circulation: Float[Array, "... n c"]
    downwash_rate: Float[Array, "... c n"]
    downwash_displacement: Float[Array, "... c n"]
    wake_scale: Float[Array, "... c"]
    dof_frequencies: Float[Array, "... n"]
    dof_names: tuple[str, ...] = dataclasses.field(default=(), metadata=dict(static=True))
    reference_dof: int | None = dataclasses.field(default=None, metadata=dict(static=True))

    @property
    def n_dof(self) -> int:
        """Number of generalised coordinates ``n``."""
        return self.mass.shape[-1]

    @property
    def n_channels(self) -> int:
        """Number of wake channels ``c``."""
        return self.circulation.shape[-1]

    @property
    def frequency_scale(self) -> Float[Array, ...]:
        """The lowest :attr:`dof_frequencies`: below ``1e-7`` of it a frequency counts as zero."""
        return jnp.min(self.dof_frequencies, axis=-1)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading (batch) axes, ``()`` for one system."""
        return tuple(self.mass.shape[:-2])

    def to_system(self) -> AeroelasticSystem:
        """The system itself (every model has ``to_system``)."""
        return self

    def validate(self) -> AeroelasticSystem:
        """Check concrete values: shapes, finite entries, a symmetric positive-definite mass.

        Traced values (inside ``jit``/``vmap``) pass; :meth:`valid_mask` covers them.

        Raises:
            ValueError: naming the first offending field.
        """
        _check_shapes(self)
        for name in _MATRIX_FIELDS + ("wake_scale", "dof_frequencies"):
            value = getattr(self, name)
            if _concrete(value) and not np.all(np.isfinite(np.asarray(value))):
                raise ValueError(f"{name}: every entry must be finite")
        if _concrete(self.wake_scale) and not np.all(np.asarray(self.wake_scale) > 0):
            raise ValueError("wake_scale: every channel's semi-chord ratio must be > 0")
        if _concrete(self.dof_frequencies) and not np.all(np.asarray(self.dof_frequencies) > 0):
            raise ValueError("dof_frequencies: every coordinate's own frequency must be > 0")
        if _concrete(self.mass) and not np.all(np.asarray(mass_is_positive_definite(self.mass))):
            raise ValueError(
                "mass: must be symmetric positive definite "
                f"(Cholesky factor with det(M) >= {SYSTEM_MASS_MARGIN:g} prod(diag M))"
            )
        for name in ("mass", "stiffness", "hysteretic_damping"):
            value = getattr(self, name)
            if _concrete(value):
                v = np.asarray(value)
                scale = max(float(np.max(np.abs(v), initial=0.0)), 1e-300)
                if np.max(np.abs(v - np.swapaxes(v, -1, -2)), initial=0.0) > 1e-10 * scale:
                    raise ValueError(f"{name}: must be symmetric")
        return self

    def valid_mask(self) -> Bool[Array, ...]:
        """Traced validity (:func:`system_valid_mask`), of the batch shape."""
        return system_valid_mask(self)


_MATRIX_FIELDS = (
    "mass",
    "stiffness",
    "viscous_damping",
    "hysteretic_damping",
    "apparent_mass",
    "aero_damping",
    "aero_stiffness",
    "circulation",
    "downwash_rate",
    "downwash_displacement",
)

register_unchecked_pytree(AeroelasticSystem)


def _concrete(value: Any) -> bool:
    return not isinstance(value, jax.core.Tracer)


def _check_shapes(system: AeroelasticSystem) -> None:
    n, c = system.n_dof, system.n_channels
    expected = {
        "mass": (n, n),
        "stiffness": (n, n),
        "viscous_damping": (n, n),
        "hysteretic_damping": (n, n),
        "apparent_mass": (n, n),
        "aero_damping": (n, n),
        "aero_stiffness": (n, n),
        "circulation": (n, c),
        "downwash_rate": (c, n),
        "downwash_displacement": (c, n),
        "wake_scale": (c,),
        "dof_frequencies": (n,),
    }
    for name, shape in expected.items():
        got = tuple(jnp.shape(getattr(system, name)))
        if got[len(got) - len(shape) :] != shape:
            raise ValueError(
                f"{name}: expected trailing shape {shape} (n={n} dofs, c={c}), got {got}"
            )
    if system.dof_names and len(system.dof_names) != n:
        raise ValueError(f"dof_names: expected {n} names, got {len(system.dof_names)}")
    if system.reference_dof is not None and not 0 <= system.reference_dof < n:
        raise ValueError(f"reference_dof: must be in [0, {n}), got {system.reference_dof}")


def mass_is_positive_definite(mass: Float[Array, "... n n"]) -> Bool[Array, ...]:
    """Traced test: ``mass`` is positive definite with :data:`SYSTEM_MASS_MARGIN` (any batch)."""
    mass = jnp.asarray(mass, dtype=float)
    factor = jnp.linalg.cholesky(0.5 * (mass + jnp.swapaxes(mass, -1, -2)))
    diagonal = jnp.diagonal(factor, axis1=-2, axis2=-1)
    log_det = 2.0 * jnp.sum(jnp.log(jnp.abs(diagonal)), axis=-1)
    log_scale = jnp.sum(jnp.log(jnp.abs(jnp.diagonal(mass, axis1=-2, axis2=-1))), axis=-1)
    # A failed Cholesky factorisation is NaN; NaN compares False.
    return jnp.all(diagonal > 0.0, axis=-1) & (log_det >= log_scale + np.log(SYSTEM_MASS_MARGIN))


def linear_system(
    mass: ArrayLike,
    stiffness: ArrayLike,
    *,
    viscous_damping: ArrayLike | None = None,
    hysteretic_damping: ArrayLike | None = None,
    apparent_mass: ArrayLike | None = None,
    aero_damping: ArrayLike | None = None,
    aero_stiffness: ArrayLike | None = None,
    circulation: ArrayLike | None = None,
    downwash_rate: ArrayLike | None = None,
    downwash_displacement: ArrayLike | None = None,
    wake_scale: ArrayLike | None = None,
    dof_frequencies: ArrayLike | None = None,
    dof_names: Sequence[str] | None = None,
    reference_dof: int | None = None,
) -> AeroelasticSystem:
    """An :class:`AeroelasticSystem` from its matrices, checked; omitted terms are zero.

    Args:
        mass, stiffness: ``(n, n)`` structural matrices.
        viscous_damping, hysteretic_damping: ``(n, n)``; zero if omitted.
        apparent_mass, aero_damping, aero_stiffness: ``(n, n)`` aerodynamic
            coefficients of ``q''``, ``U q'`` and ``U^2 q``; zero if omitted.
        circulation, downwash_rate, downwash_displacement: ``(n, c)``, ``(c, n)``,
            ``(c, n)`` wake maps; no wake channel if all are omitted.
        wake_scale: ``(c,)`` semi-chord ratios; ones if omitted.
        dof_frequencies: ``(n,)`` own frequency of each coordinate; if omitted,
            ``sqrt(K_jj / M_jj)`` (1 where ``K_jj <= 0``).
        dof_names: one name per coordinate; ``q0, q1, ...`` if omitted.
        reference_dof: coordinate modes are normalised on (``None``: largest).

    Raises:
        ValueError: a shape mismatch, a non-finite entry, or a mass matrix that
            is not symmetric positive definite, naming the field.
    """
    mass = jnp.asarray(mass, dtype=float)
    if mass.ndim != 2 or mass.shape[0] != mass.shape[1] or mass.shape[0] < 1:
        raise ValueError(f"mass: expected a square (n, n) matrix, got shape {mass.shape}")
    n = mass.shape[0]
    wake_given = [x is not None for x in (circulation, downwash_rate, downwash_displacement)]
    if any(wake_given) and not all(wake_given):
        raise ValueError(
            "circulation, downwash_rate, downwash_displacement: give all three wake maps or none"
        )
    c = int(np.shape(circulation)[-1]) if circulation is not None else 0

    def matrix(value: ArrayLike | None, shape: tuple[int, ...]) -> Array:
        return jnp.zeros(shape) if value is None else jnp.asarray(value, dtype=float)

    system = AeroelasticSystem(
        mass=mass,
        stiffness=jnp.asarray(stiffness, dtype=float),
        viscous_damping=matrix(viscous_damping, (n, n)),
        hysteretic_damping=matrix(hysteretic_damping, (n, n)),
        apparent_mass=matrix(apparent_mass, (n, n)),
        aero_damping=matrix(aero_damping, (n, n)),
        aero_stiffness=matrix(aero_stiffness, (n, n)),
        circulation=matrix(circulation, (n, c)),
        downwash_rate=matrix(downwash_rate, (c, n)),
        downwash_displacement=matrix(downwash_displacement, (c, n)),
        wake_scale=jnp.ones(c) if wake_scale is None else jnp.asarray(wake_scale, dtype=float),
        dof_frequencies=jnp.ones(n)
        if dof_frequencies is None
        else jnp.asarray(dof_frequencies, float),
        dof_names=tuple(dof_names) if dof_names is not None else tuple(f"q{i}" for i in range(n)),
        reference_dof=reference_dof,
    )
    system.validate()
    if dof_frequencies is None:
        ratio = jnp.diagonal(system.stiffness) / jnp.diagonal(system.mass)
        own = jnp.sqrt(jnp.where(ratio > 0, ratio, 1.0))
        system = dataclasses.replace(system, dof_frequencies=own)
    return system


def system_valid_mask(system: AeroelasticSystem) -> Bool[Array, ...]:
    """Traced validity of a (batched) system: finite entries and a positive-definite mass."""
    ok = mass_is_positive_definite(system.mass)
    for name in _MATRIX_FIELDS:
        ok = ok & jnp.all(jnp.isfinite(jnp.asarray(getattr(system, name))), axis=(-2, -1))
    ok = ok & jnp.all(jnp.asarray(system.wake_scale) > 0.0, axis=-1)
    return ok & jnp.all(jnp.asarray(system.dof_frequencies) > 0.0, axis=-1)


class Model(Protocol):
    """Anything that builds an :class:`AeroelasticSystem` (a section, a wing, the system itself).

    Besides ``to_system()``, a model names its coordinates (``dof_names``,
    ``n_dof``), says which one modes are normalised on (``reference_dof``) and
    checks its parameters: concrete ones by ``validate()`` (raising
    ``ValueError``), traced ones by ``valid_mask()`` (a boolean of the batch
    shape, so that a solver gives an invalid lane ``Status.INVALID_INPUT``).
    """

    @property
    def n_dof(self) -> int: ...

    @property
    def dof_names(self) -> tuple[str, ...]: ...

    @property
    def reference_dof(self) -> int | None: ...

    def to_system(self) -> AeroelasticSystem: ...

    def validate(self) -> Any: ...

    def valid_mask(self) -> Bool[Array, ...]: ...


def check_model(model: Any) -> None:
    """Raise ``TypeError`` for an object that is not a model (no ``to_system()``)."""
    if not callable(getattr(model, "to_system", None)):
        raise TypeError(
            "expected a model with to_system() (Section, AeroelasticSystem), "
            f"got {type(model).__name__}"
        )


def as_system(model: Model) -> AeroelasticSystem:
    """The :class:`AeroelasticSystem` of a model (``model.to_system()``).

    Raises:
        TypeError: for an object that is not a model (:func:`check_model`).
    """
    check_model(model)
    return model.to_system()


def frequency_domain_aero(
    system: AeroelasticSystem,
    reduced_frequency: ArrayLike,
    wake: Callable[[Array], Array] | ArrayLike,
) -> Complex[Array, "n n"]:
    """``Q(k)``: harmonic generalised aerodynamic force per ``U^2``, shape ``(n, n)``.

    Args:
        system: one system.
        reduced_frequency: ``k`` on the reference semi-chord (scalar).
        wake: the wake function ``C`` (a callable of the reduced frequency,
            evaluated at each channel's ``k s_j``), or its value(s) at ``k``
            when every channel has the reference semi-chord (``1`` for the
            quasi-steady model).
    """
    k = jnp.asarray(reduced_frequency)
    values = (
        wake(k * system.wake_scale)
        if callable(wake)
        else jnp.broadcast_to(jnp.asarray(wake), system.wake_scale.shape)
    )
    downwash = 1j * k * system.downwash_rate + system.downwash_displacement
    return (
        k * k * system.apparent_mass
        - 1j * k * system.aero_damping
        - system.aero_stiffness
        + (system.circulation * values[None, :]) @ downwash
    )


def static_aero_stiffness(system: AeroelasticSystem) -> Float[Array, "n n"]:
    """Steady aerodynamic stiffness ``Q(0)`` per ``U^2``.

    ``K - U^2 Q(0)`` is singular at the divergence speeds.
    """
    return -system.aero_stiffness + system.circulation @ system.downwash_displacement


def merge_wake_channels(system: AeroelasticSystem) -> AeroelasticSystem:
    """The same system with its wake channels merged into at most ``n``, for equal wake scales.

    When every channel has the same semi-chord ratio the wake operator is one
    linear operator applied channel by channel, so
    ``F diag(C) (D q' + U E q) = C (F D q' + U F E q)``: ``n`` channels with
    ``F = I``, ``D = F D`` and ``E = F E`` carry the same loads with fewer lag
    states. The caller vouches that the scales are equal (only the first is
    used); a system with ``c <= n`` channels is returned as it is.
    """
    n, c = system.n_dof, system.n_channels
    if c <= n:
        return system
    scale = system.wake_scale[..., :1]
    return dataclasses.replace(
        system,
        circulation=jnp.broadcast_to(jnp.eye(n), system.circulation.shape[:-1] + (n,)),
        downwash_rate=system.circulation @ system.downwash_rate,
        downwash_displacement=system.circulation @ system.downwash_displacement,
        wake_scale=jnp.broadcast_to(scale, scale.shape[:-1] + (n,)),
    )
