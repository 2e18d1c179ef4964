"""The p-k method (Hassig 1971) with exact (or any) wake function.

For a speed ``U`` and a trial reduced frequency ``k`` the harmonic aerodynamic
matrix is split as ``Q(k) = Q_R + i Q_I`` (real matrices). Writing the motion
as ``q = q_hat e^{p tau}`` and replacing ``i`` by ``p / omega = p / (k U)`` in
the out-of-phase terms (Hassig's linearisation, exact at ``Re p = 0``):

    i U^2 Q_I  ->  p (U / k) Q_I,        i G_h  ->  p G_h / (k U),

the eigenproblem is the quadratic ``det(p^2 M + p D_eff + K_eff) = 0`` with

    K_eff = K - U^2 Q_R,      D_eff = (G_h / U - U Q_I) / k,

solved as the ``2n x 2n`` real first-order system
``[[0, I], [-M^{-1} K_eff, -M^{-1} D_eff]]``. For each mode, ``k`` is iterated
to the fixed point ``k = Im p / U`` (the mode followed by eigenvector
correlation, ``MAC`` on the displacement part). At ``Re p = 0`` the
linearisation is exact, so the p-k flutter point coincides with the V-g one
(:mod:`jaxflutter.vg`) for any structural damping; away from it ``Re p`` is
an approximation of the true decay rate (in units of ``omega_alpha``).

Modes are labelled as in V-g: column ``j`` of every curve is the mode that
is dominated by ``section.dofs[j]`` at the lowest speed (in-vacuo modes of
``M^{-1} K``; share of ``|v_j|`` plus frequency nearest the dof's own). Flutter
is the lowest speed at which a tracked mode's ``Re p`` crosses 0 upward,
refined by a safeguarded false-position solve in ``U`` (each evaluation a
converged inner ``k`` iteration). The solve is fixed-cost and jittable; the
speed is differentiable by implicit differentiation.

Divergence (a real root through ``p = 0``, ``k -> 0``) is not followed by
the oscillatory-mode iteration; as in V-g it is taken from
:func:`~jaxflutter.divergence.divergence_speed`.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Complex, Float, Int

from .flutter import FlutterResult, normalise_mode, status_code
from .matrices import (
    frequency_domain_aero,
    hysteretic_damping_matrix,
    mass_matrix,
    stiffness_matrix,
)
from .onset import flutter_then_divergence
from .section import Section
from .vg import (
    Wake,
    _best_assignment,
    _illinois,
    _label_order,
    _mac,
    _permutations,
    _root_eigenvalue,
    _scalar_tangent_solve,
    vg_matrix,
    wake_function,
)

__all__ = [
    "PKAnalysis",
    "PKCurves",
    "PKOptions",
    "pk_analysis",
    "pk_curves",
    "pk_flutter",
    "pk_matrix",
]

#: Smallest reduced frequency used in the iteration (``Q_I / k`` grows like ``log k``).
_K_FLOOR = 1e-6


class PKOptions(NamedTuple):
    """Static settings of the p-k sweep and flutter solve (hashable).

    The speed grid is ``vmax * (low_speed_fraction + (1 - low_speed_fraction) * t)``,
    ``t`` uniform on ``[0, 1]`` with ``n_speeds`` points.
    """

    n_speeds: int = 100
    low_speed_fraction: float = 0.02
    n_k_iterations: int = 40
    n_refine: int = 50
    k_tolerance: float = 1e-12
    speed_tolerance: float = 1e-10


#: The default :class:`PKOptions`.
DEFAULT_PK_OPTIONS = PKOptions()


def pk_matrix(
    section: Section, speed: ArrayLike, reduced_frequency: ArrayLike, wake: Wake = "exact"
) -> Float[Array, "m m"]:
    """The p-k first-order matrix at ``(U, k)``, shape ``(2 n_dof, 2 n_dof)``, real.

    Eigenvalues ``p`` are in units of ``omega_alpha``; the first ``n_dof``
    components of an eigenvector are the mode shape.
    """
    u = jnp.asarray(speed, dtype=float)
    k = jnp.maximum(jnp.asarray(reduced_frequency, dtype=float), _K_FLOOR)
    q = frequency_domain_aero(section, k, wake_function(wake)(k))
    mass = mass_matrix(section)
    k_eff = stiffness_matrix(section) - u * u * jnp.real(q)
    d_eff = (hysteretic_damping_matrix(section) / u - u * jnp.imag(q)) / k
    n = section.n_dof
    top = jnp.concatenate([jnp.zeros((n, n)), jnp.eye(n)], axis=1)
    bottom = -jnp.linalg.solve(mass, jnp.concatenate([k_eff, d_eff], axis=1))
    return jnp.concatenate([top, bottom], axis=0)


def _pick(values: Array, vectors: Array, reference: Array, n: int) -> Array:
    """Index of the upper-half-plane eigenvalue whose mode best matches ``reference``."""
    mac = _mac(reference[:, None], vectors[:n])[0]
    return jnp.argmax(jnp.where(jnp.imag(values) > 0, mac, -1.0 + mac))


def _converge_k(section, speed, k0, reference, wake, options: PKOptions):
    """Fixed-point iteration ``k <- Im p(k) / U`` for one mode.

    Returns ``(p, mode, k, converged)``; ``mode`` is the displacement part of
    the eigenvector, ``k`` the last iterate.
    """
    n = section.n_dof

    def body(_, state):
        k, _, _, _ = state
        values, vectors = jnp.linalg.eig(pk_matrix(section, speed, k, wake))
        i = _pick(values, vectors, reference, n)
        p = values[i]
        k_new = jnp.maximum(jnp.imag(p) / speed, _K_FLOOR)
        return k_new, p, vectors[:n, i], jnp.abs(k_new - k)

    init = (jnp.asarray(k0, dtype=float), jnp.asarray(0j), reference.astype(complex), jnp.inf)
    k, p, mode, step = jax.lax.fori_loop(0, options.n_k_iterations, body, init)
    converged = step <= options.k_tolerance * jnp.maximum(1.0, k)
    return p, mode, k, converged


class PKCurves(NamedTuple):
    """Tracked p-k curves; column ``j`` is the mode labelled ``section.dofs[j]``.

    Attributes:
        speed: the speed grid ``V / (b omega_alpha)``, shape ``(n_speeds,)``.
        eigenvalue: ``p`` (units of ``omega_alpha``), ``(n_speeds, n_dof)``.
        growth_rate: ``Re p``, > 0 unstable, ``(n_speeds, n_dof)``.
        frequency: ``Im p = omega / omega_alpha``, ``(n_speeds, n_dof)``.
        reduced_frequency: converged ``k = Im p / U``, ``(n_speeds, n_dof)``.
        damping: ``g = 2 Re p / Im p``, comparable to the V-g damping near
            ``g = 0``, ``(n_speeds, n_dof)``.
        eigenvector: mode shapes (normalised), ``(n_speeds, n_dof, n_dof)``.
        converged: whether each inner ``k`` iteration converged on a root no other
            mode claims (``False`` where a mode was lost), ``(n_speeds, n_dof)``.
    """

    speed: Float[Array, " n_u"]
    eigenvalue: Complex[Array, "n_u n"]
    growth_rate: Float[Array, "n_u n"]
    frequency: Float[Array, "n_u n"]
    reduced_frequency: Float[Array, "n_u n"]
    damping: Float[Array, "n_u n"]
    eigenvector: Complex[Array, "n_u n n"]
    converged: Bool[Array, "n_u n"]


def speed_grid(vmax: ArrayLike, options: PKOptions = DEFAULT_PK_OPTIONS) -> Float[Array, " n_u"]:
    """The increasing p-k speed grid (see :class:`PKOptions`)."""
    f = options.low_speed_fraction
    return jnp.asarray(vmax, dtype=float) * (
        f + (1.0 - f) * jnp.linspace(0.0, 1.0, options.n_speeds)
    )


def _in_vacuo_modes(section: Section) -> tuple[Array, Array]:
    """Natural frequencies and modes (columns) ordered by dominant dof."""
    w2, vec = jnp.linalg.eig(jnp.linalg.solve(mass_matrix(section), stiffness_matrix(section)))
    omega = jnp.sqrt(jnp.abs(jnp.real(w2)))
    order = _label_order(section, vec, omega, _permutations(section.n_dof))
    return omega[order], vec[:, order]


def pk_curves(
    section: Section,
    wake: Wake = "exact",
    vmax: ArrayLike = 5.0,
    options: PKOptions = DEFAULT_PK_OPTIONS,
    speeds: ArrayLike | None = None,
) -> PKCurves:
    """p-k sweep over speed with mode tracking (one section; jittable with static wake/options).

    Args:
        section: one section.
        wake: ``"exact"``, a lag approximation, or ``QUASI_STEADY``.
        vmax: highest speed, ``V / (b omega_alpha)`` (sets the default grid).
        options: grid and iteration settings.
        speeds: optional increasing speed grid overriding the default.

    Returns:
        :class:`PKCurves`.
    """
    section = jax.lax.stop_gradient(section)
    us = speed_grid(vmax, options) if speeds is None else jnp.asarray(speeds, dtype=float)
    omega0, modes0 = _in_vacuo_modes(section)
    perms = _permutations(section.n_dof)

    def step(carry, u):
        ks, refs = carry
        p, vec, k, conv = jax.vmap(
            lambda k0, ref: _converge_k(section, u, k0, ref, wake, options), in_axes=(0, 1)
        )(ks, refs)
        vec = vec.T  # columns are modes
        # Keep a one-to-one assignment (two modes may not claim the same root).
        mac = _mac(refs, vec)
        order = _best_assignment(mac, perms)
        p, vec, k, conv = p[order], vec[:, order], k[order], conv[order]
        # Two iterations that ended on the same root: the worse-matching one has lost
        # its mode (typically a heavily damped branch past flutter); flag it.
        fit = mac[jnp.arange(p.shape[0]), order]
        same = jnp.abs(p[:, None] - p[None, :]) <= 1e-7 * jnp.abs(p[:, None])
        same = same & ~jnp.eye(p.shape[0], dtype=bool)
        lost = jnp.any(same & (fit[:, None] < fit[None, :]), axis=1)
        return (k, vec), (p, vec, k, conv & ~lost)

    init = (omega0 / us[0], modes0.astype(complex))
    _, (p, vec, k, conv) = jax.lax.scan(step, init, us)
    vec = jax.vmap(jax.vmap(lambda v: normalise_mode(section, v), in_axes=1, out_axes=1))(vec)
    re, im = jnp.real(p), jnp.imag(p)
    return PKCurves(us, p, re, im, k, 2.0 * re / jnp.where(im != 0, im, jnp.nan), vec, conv)


class PKAnalysis(NamedTuple):
    """Full p-k result (fields as in :class:`~jaxflutter.vg.VGAnalysis`).

    Attributes:
        result: onset (flutter, or divergence from ``divergence_speed`` when first).
        flutter: the p-k flutter crossing alone.
        flutter_mode: column of the fluttering mode, -1 if none.
        unstable_at_low_speed: ``Re p > 0`` at the lowest speed of the grid, ``(n_dof,)``.
        divergence_speed: static divergence speed (``inf`` if none).
        curves: the tracked :class:`PKCurves`.
    """

    result: FlutterResult
    flutter: FlutterResult
    flutter_mode: Int[Array, ""]
    unstable_at_low_speed: Bool[Array, " n"]
    divergence_speed: Float[Array, ""]
    curves: PKCurves


def _lowest_crossing(curves: PKCurves, vmax: Array):
    u, g = curves.speed[:, None], curves.growth_rate
    g0, g1 = g[:-1], g[1:]
    u0, u1 = u[:-1], u[1:]
    ok = (g0 <= 0) & (g1 > 0) & jnp.isfinite(g0) & jnp.isfinite(g1)
    ok = ok & curves.converged[:-1] & curves.converged[1:] & (jnp.imag(curves.eigenvalue[1:]) > 0)
    estimate = u0 - g0 * (u1 - u0) / jnp.where(g1 != g0, g1 - g0, 1.0)
    ok = ok & (estimate <= vmax)
    score = jnp.where(ok, estimate, jnp.inf)
    flat = jnp.argmin(score)
    j, mode = jnp.unravel_index(flat, score.shape)
    return jnp.any(ok), j, mode


def pk_analysis(
    section: Section,
    wake: Wake = "exact",
    vmax: ArrayLike = 5.0,
    options: PKOptions = DEFAULT_PK_OPTIONS,
) -> PKAnalysis:
    """p-k sweep, flutter point and divergence check (one section; jit/vmap-able).

    The flutter speed is differentiable in the section fields: at the root,
    ``Re p(U; theta) = 0`` with ``k = Im p / U`` is exactly the V-g condition
    ``g(k; theta) = 0``, so the implicit derivative is taken on that form (the
    converged ``k`` iteration is not differentiated through).

    Args:
        section: one section.
        wake: ``"exact"`` (default), a lag approximation, or ``QUASI_STEADY``.
        vmax: upper end of the speed range, ``V / (b omega_alpha)``.
        options: grid and iteration settings (static).

    Returns:
        :class:`PKAnalysis`.
    """
    vmax = jnp.asarray(vmax, dtype=float)
    curves = pk_curves(section, wake, vmax, options)
    held = jax.lax.stop_gradient(section)
    found, j, mode = _lowest_crossing(jax.lax.stop_gradient(curves), vmax)
    u_a, u_b = curves.speed[j], curves.speed[j + 1]
    g_a, g_b = curves.growth_rate[j, mode], curves.growth_rate[j + 1, mode]
    k_start = curves.reduced_frequency[j + 1, mode]
    reference = curves.eigenvector[j + 1, :, mode]

    def growth(u):
        p, vec, k, conv = _converge_k(held, u, k_start, reference, wake, options)
        return jnp.real(p), (p, vec, k, conv)

    def grid_aux(i):
        return (
            curves.eigenvalue[i, mode],
            curves.eigenvector[i, :, mode],
            curves.reduced_frequency[i, mode],
            curves.converged[i, mode],
        )

    u_root, (p, vector, k_root, k_conv), done = _illinois(
        growth,
        jnp.where(found, u_a, 1.0),
        jnp.where(found, u_b, 2.0),
        jnp.where(found, g_a, -1.0),
        jnp.where(found, g_b, 1.0),
        grid_aux(j),
        grid_aux(j + 1),
        options.n_refine,
        options.speed_tolerance,
    )
    converged = done & k_conv
    # Harmless stand-ins where there is no crossing (keeps masked derivatives finite).
    ok = found & (jnp.imag(p) > 0)
    p = jnp.where(ok, p, 1j)
    k_root = jnp.where(ok, k_root, 1.0)
    u_root = jnp.where(ok, u_root, 1.0)
    u_root, p, vector, k_root = jax.lax.stop_gradient((u_root, p, vector, k_root))

    # Differentiable speed: at the root Re p = 0 and k = Im p / U is the V-g
    # condition g(k) = 0 with Lambda = 1 / (Im p)^2 and the same mode, so the
    # implicit derivative is taken on the V-g form (no iteration is differentiated).
    lam_held = (1.0 + 0j) / jnp.imag(p) ** 2

    def g_of_k(k):
        lam = _root_eigenvalue(vg_matrix(section, k, wake), lam_held, vector)
        return jnp.imag(lam) / jnp.real(lam)

    k_diff = jax.lax.custom_root(g_of_k, k_root, lambda _, x: x, _scalar_tangent_solve)
    lam = _root_eigenvalue(vg_matrix(section, k_diff, wake), lam_held, vector)
    omega_diff = 1.0 / jnp.sqrt(jnp.real(lam))
    # Value from the p-k solve (Im p, U); derivative from the V-g form of the same root.
    speed = u_root + (omega_diff / k_diff - jax.lax.stop_gradient(omega_diff / k_diff))
    omega = jnp.imag(p) + (omega_diff - jax.lax.stop_gradient(omega_diff))
    slope = (g_b - g_a) / (u_b - u_a)

    low = curves.growth_rate[0] > 0
    from_rest = jnp.any(low)
    finite = jnp.all(jnp.isfinite(curves.eigenvalue[0]))
    status = status_code(finite, found, converged, from_rest)
    flutter, result, u_div = flutter_then_divergence(
        section, found, speed, omega, omega / speed, vector, status, slope, vmax
    )
    return PKAnalysis(
        result=result,
        flutter=flutter,
        flutter_mode=jnp.where(found, mode, -1).astype(jnp.int32),
        unstable_at_low_speed=low,
        divergence_speed=u_div,
        curves=curves,
    )


def pk_flutter(
    section: Section,
    wake: Wake = "exact",
    vmax: ArrayLike = 5.0,
    options: PKOptions = DEFAULT_PK_OPTIONS,
    *,
    include_divergence: bool = True,
) -> FlutterResult:
    """Onset of instability by the p-k method (one section; jit/vmap/grad-able).

    Args:
        section: one section.
        wake: ``"exact"`` (Theodorsen), a lag approximation, or ``QUASI_STEADY``.
        vmax: upper end of the speed range, ``V / (b omega_alpha)``.
        options: grid and iteration settings (static).
        include_divergence: report a static divergence below the flutter speed
            as the onset (default), or return the p-k flutter crossing alone.

    Returns:
        :class:`~jaxflutter.flutter.FlutterResult` (speeds in ``V/(b omega_alpha)``,
        frequencies in ``omega_alpha``).
    """
    analysis = pk_analysis(section, wake, vmax, options)
    return analysis.result if include_divergence else analysis.flutter
