"""Static aeroelastic divergence: where ``K - U^2 Q(0)`` becomes singular."""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array

from .matrices import static_aero_stiffness, stiffness_matrix
from .section import Section, valid_mask


def divergence_speeds(section: Section) -> Array:
    """Every static divergence speed, ascending, shape ``(n_dof,)``; ``inf`` pads the rest.

    ``K q = U^2 Q(0) q`` has a real solution ``U = mu^{-1/2}`` for each real,
    positive eigenvalue ``mu`` of ``K^{-1} Q(0)``.

    Raises:
        ValueError: a concrete section outside the ranges of
            :meth:`~jaxflutter.section.Section.validate`. A traced invalid section
            (``jit``/``vmap``) gives NaN speeds instead of plausible ones.
    """
    section.validate()
    valid = valid_mask(section)
    mu = jnp.linalg.eigvals(
        jnp.linalg.solve(stiffness_matrix(section), static_aero_stiffness(section))
    )
    real = jnp.abs(jnp.imag(mu)) <= 1e-9 * jnp.maximum(jnp.abs(mu), 1e-300)
    ok = real & (jnp.real(mu) > 0)
    safe = jnp.where(ok, jnp.real(mu), 1.0)
    return jnp.where(valid, sort_few(jnp.where(ok, 1.0 / jnp.sqrt(safe), jnp.inf)), jnp.nan)


def ranks(values: Array) -> Array:
    """Position of each entry of a short 1-D array in its ascending order (ties by index).

    ``O(n^2)`` comparisons: for a handful of values, cheaper under ``vmap`` on CPU
    than a general sort.
    """
    index = jnp.arange(values.shape[0])
    before = (values[None, :] < values[:, None]) | (
        (values[None, :] == values[:, None]) & (index[None, :] < index[:, None])
    )
    return jnp.sum(before, axis=1)


def sort_few(values: Array) -> Array:
    """``jnp.sort`` of a short 1-D array by :func:`ranks` and one scatter.

    For the handful of divergence speeds: a general sort under ``vmap`` costs
    more on CPU than the eigenproblem that produced them. Ties keep their order.
    """
    return jnp.zeros_like(values).at[ranks(values)].set(values)


def divergence_speed(section: Section) -> Array:
    """Lowest divergence speed ``U_D = V_D / (b omega_alpha)``; ``inf`` if there is none.

    ``K q = U^2 Q(0) q`` gives ``1/U^2`` as the eigenvalues ``mu`` of
    ``K^{-1} Q(0)``; divergence happens at the real, positive ``mu`` of largest
    value. Differentiable (eigenvalue derivative) wherever that ``mu`` is simple.
    Every wake model shares this value, since ``C(0) = 1`` for all of them.

    Returns:
        Scalar; ``+inf`` when no real positive ``mu`` exists, NaN for a traced
        invalid section.

    Raises:
        ValueError: a concrete section out of range.
    """
    return divergence_speeds(section)[0]
