"""The V-g (k) method: harmonic motion with exact (or any) wake function.

Harmonic motion ``q = q_hat e^{i omega tau}`` (``tau = omega_alpha t``) at a
reduced frequency ``k = omega / U`` gives the aerodynamic force
``U^2 Q(k) q_hat`` (:func:`~jaxflutter.matrices.frequency_domain_aero`). The
neutral-motion equation is made solvable for every ``k`` by an artificial
hysteretic damping ``g`` on the (complex) structural stiffness:

    (K + i G_h)(1 + i g) q = omega^2 (M + Q(k) / k^2) q,

``G_h`` the section's own structural damping
(:func:`~jaxflutter.matrices.hysteretic_damping_matrix`). The eigenvalues
``Lambda = (1 + i g) / omega^2`` of ``(K + i G_h)^{-1} (M + Q(k)/k^2)`` give

    omega = 1 / sqrt(Re Lambda),   g = Im Lambda / Re Lambda,   U = omega / k.

Sign convention: with ``e^{+i omega tau}`` a hysteretic term ``+i g K`` is a
dissipative force (it leads the displacement by 90 degrees), so ``g`` is the
damping the structure would *need* to oscillate harmonically: ``g < 0`` means
the airstream damps the mode (stable), ``g > 0`` means it feeds energy into it
(unstable) -- the paper's V-g plots. Because ``G_h`` already carries the
section's ``g_s``, a mode flutters where its ``g`` rises through 0; for equal
``g_s`` on every dof, ``(1 + i g_s)(1 + i g) = 1 + i g_total`` exactly when
``g = 0`` and ``g_total = g_s``, i.e. the paper's "g rises through g_s".

The method sweeps a decreasing geometric grid of ``k`` (high ``k`` = low
speed), tracks the modes from one ``k`` to the next by eigenvector
correlation (``MAC = |v_i^H v_j| / (|v_i| |v_j|)``, the best of all ``n!``
assignments, ``n <= 3``) and labels each tracked mode by the dof it is
dominated by at the lowest speed (largest ``|v_j|`` and frequency nearest
to that dof's uncoupled frequency), so that
column ``j`` of every curve array is the mode labelled ``section.dofs[j]``.

Flutter is the lowest speed at which a tracked mode's ``g`` crosses 0 upward
as the speed increases; the crossing is refined by a safeguarded
false-position (Illinois) solve on ``g(k)`` of that mode, with the mode
followed by eigenvector correlation, to a relative tolerance of ``1e-10`` in
``k``. The solve is fixed-cost and jittable, and the speed is differentiable
by implicit differentiation (``jax.lax.custom_root``).

Divergence is not found by V-g: it is the ``k -> 0`` limit, where
``omega -> 0`` and ``U = omega / k`` is ``0/0``. :func:`vg_flutter`
therefore takes the divergence speed from
:func:`~jaxflutter.divergence.divergence_speed` (exact, every wake model has
``C(0) = 1``) and reports ``Kind.DIVERGENCE`` when it comes first.

Modes already unstable at the lowest analysed speed (``g > 0`` there: the
near-neutral modes MODEL.md mentions at ``g_s = 0``, e.g. the camber mode of
``a = 0, kappa = 0.2, omega_zeta = omega_alpha, omega_delta = 0.8 omega_alpha``)
are reported in :attr:`VGAnalysis.unstable_at_low_speed`. The flutter point is
still the lowest *upward crossing* (``speed`` finite if there is one), and the
status is ``Status.UNSTABLE_FROM_REST`` to flag that the system is already
unstable below it (with ``kind`` NONE and ``speed = inf`` if there is no
crossing at all). The state-space solver reports such cases as an onset near
``U = 0``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Complex, Float, Int

from .flutter import FlutterResult, normalise_mode, status_code
from .lags import LagApproximation, theodorsen_approx
from .matrices import (
    frequency_domain_aero,
    hysteretic_damping_matrix,
    mass_matrix,
    stiffness_matrix,
    uncoupled_frequencies,
)
from .onset import flutter_then_divergence
from .section import Section
from .statespace import left_eigenvectors
from .theodorsen import theodorsen

__all__ = [
    "VGAnalysis",
    "VGCurves",
    "VGOptions",
    "Wake",
    "mode_labels",
    "reduced_frequency_grid",
    "vg_analysis",
    "vg_curves",
    "vg_eigen",
    "vg_flutter",
    "vg_matrix",
    "wake_function",
]

#: A wake model: ``"exact"`` (Theodorsen's ``C(k)``), a lag approximation
#: (``JONES``, a fit, or ``QUASI_STEADY`` for ``C = 1``).
Wake = str | LagApproximation


class VGOptions(NamedTuple):
    """Static settings of the V-g sweep and flutter solve (hashable).

    The ``k`` grid is geometric, ``n_k`` points from
    ``k_max = max(omega_i) / (low_speed_fraction * vmax)`` down to
    ``k_min = min(omega_i) / (high_speed_factor * vmax)``, ``omega_i`` the
    uncoupled frequencies; so each mode is followed from about
    ``low_speed_fraction * vmax`` to beyond ``vmax``.
    """

    n_k: int = 240
    low_speed_fraction: float = 0.02
    high_speed_factor: float = 10.0
    n_refine: int = 60
    k_tolerance: float = 1e-10


#: The default :class:`VGOptions`.
DEFAULT_VG_OPTIONS = VGOptions()


def wake_function(wake: Wake) -> Callable[[Array], Array]:
    """The wake function ``C(k)`` of a wake model (``"exact"`` or a lag approximation)."""
    if isinstance(wake, str):
        if wake != "exact":
            raise ValueError(f"wake must be 'exact' or a LagApproximation, got {wake!r}")
        return theodorsen
    if isinstance(wake, LagApproximation):
        return lambda k: theodorsen_approx(wake, k)
    raise ValueError(f"wake must be 'exact' or a LagApproximation, got {type(wake).__name__}")


def vg_matrix(
    section: Section, reduced_frequency: ArrayLike, wake: Wake = "exact"
) -> Complex[Array, "n n"]:
    """``(K + i G_h)^{-1} (M + Q(k)/k^2)`` at one reduced frequency, shape ``(n_dof, n_dof)``.

    Its eigenvalues are ``Lambda = (1 + i g) / omega^2`` (``omega`` in units of
    ``omega_alpha``). One section; ``k > 0`` scalar.
    """
    k = jnp.asarray(reduced_frequency, dtype=float)
    q = frequency_domain_aero(section, k, wake_function(wake)(k))
    stiff = stiffness_matrix(section) + 1j * hysteretic_damping_matrix(section)
    return jnp.linalg.solve(stiff, mass_matrix(section) + q / (k * k))


def _mode_quantities(lam: Array, k: Array) -> tuple[Array, Array, Array]:
    """``(speed, g, omega)`` from ``Lambda`` (NaN where ``Re Lambda <= 0``)."""
    re = jnp.real(lam)
    ok = re > 0
    safe = jnp.where(ok, re, 1.0)
    omega = jnp.where(ok, 1.0 / jnp.sqrt(safe), jnp.nan)
    g = jnp.where(ok, jnp.imag(lam) / safe, jnp.nan)
    return omega / k, g, omega


def vg_eigen(
    section: Section, reduced_frequency: ArrayLike, wake: Wake = "exact"
) -> tuple[Complex[Array, " n"], Complex[Array, "n n"]]:
    """Eigenvalues ``Lambda`` ``(n,)`` and eigenvectors (columns, ``(n, n)``) of :func:`vg_matrix`.

    Not differentiable (eigenvectors); untracked order.
    """
    return jnp.linalg.eig(jax.lax.stop_gradient(vg_matrix(section, reduced_frequency, wake)))


def _permutations(n: int) -> Array:
    return jnp.asarray(list(itertools.permutations(range(n))), dtype=jnp.int32)


def _mac(a: Array, b: Array) -> Array:
    """``MAC[i, j] = |a_i^H b_j| / (|a_i| |b_j|)`` for the columns of ``a`` and ``b``."""
    num = jnp.abs(jnp.conj(a).T @ b)
    den = jnp.linalg.norm(a, axis=0)[:, None] * jnp.linalg.norm(b, axis=0)[None, :]
    return num / jnp.where(den > 0, den, 1.0)


def _best_assignment(score: Array, perms: Array) -> Array:
    """Permutation ``p`` maximising ``sum_i score[i, p[i]]`` (exhaustive, ``n <= 3``)."""
    rows = jnp.arange(score.shape[0])
    totals = jax.vmap(lambda p: jnp.sum(score[rows, p]))(perms)
    return perms[jnp.argmax(totals)]


def _label_order(section: Section, vectors: Array, frequencies: Array, perms: Array) -> Array:
    """Column order putting the mode dominated by dof ``j`` in column ``j`` (one-to-one).

    A mode's affinity to dof ``j`` adds its share ``|v_j|^2 / |v|^2`` of the
    non-dimensional coordinates ``(zeta/b, alpha, delta/b)`` and the closeness
    ``1 / (1 + |log(omega / omega_j)|)`` of its frequency to the dof's own
    uncoupled frequency ``omega_j``; the assignment maximises the total. (With
    coupled plunge-camber modes both terms matter: in region A the mode with
    ``|v_zeta| = 0.3, |v_delta| = 1`` near ``omega_delta`` is the camber mode,
    as in the paper's Table 1.)
    """
    weight = jnp.abs(vectors) ** 2
    share = weight / jnp.sum(weight, axis=0, keepdims=True)  # [dof, mode]
    own = uncoupled_frequencies(section)[:, None]
    safe = jnp.where(jnp.isfinite(frequencies) & (frequencies > 0), frequencies, 1e-300)
    closeness = 1.0 / (1.0 + jnp.abs(jnp.log(safe[None, :] / own)))
    return _best_assignment(share + closeness, perms)


def _track(vectors: Array, perms: Array, first_order: Array) -> Array:
    """Permutations ordering the modes of every grid point consistently with the first.

    ``vectors``: ``(n_k, n, n)`` eigenvectors (columns). Returns ``(n_k, n)``.
    """

    def step(previous, current):
        order = _best_assignment(_mac(previous, current), perms)
        chosen = current[:, order]
        return chosen, order

    first = vectors[0][:, first_order]
    _, orders = jax.lax.scan(step, first, vectors[1:])
    return jnp.concatenate([first_order[None], orders], axis=0)


def reduced_frequency_grid(
    section: Section, vmax: ArrayLike = 5.0, options: VGOptions = DEFAULT_VG_OPTIONS
) -> Float[Array, " n_k"]:
    """The decreasing geometric ``k`` grid of the sweep (see :class:`VGOptions`)."""
    omega = uncoupled_frequencies(section)
    vmax = jnp.asarray(vmax, dtype=float)
    k_max = jnp.max(omega) / (options.low_speed_fraction * vmax)
    k_min = jnp.min(omega) / (options.high_speed_factor * vmax)
    t = jnp.linspace(0.0, 1.0, options.n_k)
    return jnp.exp(jnp.log(k_max) + t * (jnp.log(k_min) - jnp.log(k_max)))


class VGCurves(NamedTuple):
    """Tracked V-g curves; column ``j`` is the mode labelled ``section.dofs[j]``.

    Attributes:
        reduced_frequency: the ``k`` grid, decreasing, shape ``(n_k,)``.
        speed: ``U = omega / k`` in ``V / (b omega_alpha)``, shape ``(n_k, n_dof)``.
        damping: required artificial damping ``g`` (> 0 unstable), ``(n_k, n_dof)``.
        frequency: ``omega / omega_alpha``, ``(n_k, n_dof)``.
        eigenvalue: ``Lambda = (1 + i g) / omega^2``, ``(n_k, n_dof)``.
        eigenvector: mode shapes (columns, normalised by
            :func:`~jaxflutter.flutter.normalise_mode`), ``(n_k, n_dof, n_dof)``.
    """

    reduced_frequency: Float[Array, " n_k"]
    speed: Float[Array, "n_k n"]
    damping: Float[Array, "n_k n"]
    frequency: Float[Array, "n_k n"]
    eigenvalue: Complex[Array, "n_k n"]
    eigenvector: Complex[Array, "n_k n n"]


def mode_labels(section: Section) -> tuple[str, ...]:
    """Labels of the tracked modes (columns of :class:`VGCurves`): the section's dofs."""
    return section.dofs


def vg_curves(
    section: Section,
    wake: Wake = "exact",
    vmax: ArrayLike = 5.0,
    options: VGOptions = DEFAULT_VG_OPTIONS,
    reduced_frequencies: ArrayLike | None = None,
) -> VGCurves:
    """V-g sweep with mode tracking (one section; jittable with static ``wake`` name/options).

    Args:
        section: one section.
        wake: ``"exact"``, a :class:`~jaxflutter.lags.LagApproximation` or ``QUASI_STEADY``.
        vmax: highest speed of interest, ``V / (b omega_alpha)`` (sets the default ``k`` grid).
        options: grid settings.
        reduced_frequencies: optional decreasing ``k`` grid overriding the default.

    Returns:
        :class:`VGCurves` (arrays ``(n_k, n_dof)``).
    """
    section = jax.lax.stop_gradient(section)
    if reduced_frequencies is None:
        ks = reduced_frequency_grid(section, vmax, options)
    else:
        ks = jnp.asarray(reduced_frequencies, dtype=float)
    lam, vec = jax.vmap(lambda k: vg_eigen(section, k, wake))(ks)
    perms = _permutations(section.n_dof)
    first_omega = 1.0 / jnp.sqrt(jnp.abs(jnp.real(lam[0])))
    orders = _track(vec, perms, _label_order(section, vec[0], first_omega, perms))
    lam = jnp.take_along_axis(lam, orders, axis=1)
    vec = jnp.take_along_axis(vec, orders[:, None, :], axis=2)
    vec = jax.vmap(jax.vmap(lambda v: normalise_mode(section, v), in_axes=1, out_axes=1))(vec)
    speed, g, omega = _mode_quantities(lam, ks[:, None])
    return VGCurves(ks, speed, g, omega, lam, vec)


# ---- flutter point ------------------------------------------------------------------


def _pick_mode(vectors: Array, reference: Array) -> Array:
    """Index of the column of ``vectors`` best matching ``reference`` (MAC)."""
    return jnp.argmax(_mac(reference[:, None], vectors)[0])


def _tracked(section: Section, k: Array, wake: Wake, reference: Array) -> tuple[Array, Array]:
    """Tracked ``Lambda`` at ``k`` and its eigenvector (not differentiated)."""
    values, vectors = vg_eigen(section, k, wake)
    i = _pick_mode(vectors, reference)
    return values[i], vectors[:, i]


@jax.custom_jvp
def _root_eigenvalue(matrix: Array, lam: Array, vec: Array) -> Array:
    """The tracked eigenvalue ``lam`` (eigenvector ``vec``) of ``matrix``, found by a solver.

    The primal value is ``lam`` itself, so a forward (no-derivative)
    evaluation needs no further eigen-decomposition; the tangent is the
    simple-eigenvalue perturbation ``u^T dA v`` (``v`` the right eigenvector
    matching ``vec``, ``u^T`` the matching row of ``V^{-1}``). So derivatives
    do not depend on the iterations that found the root. ``lam`` and ``vec``
    are not differentiated.
    """
    del matrix, vec
    return lam


@_root_eigenvalue.defjvp
def _root_eigenvalue_jvp(primals, tangents):
    matrix, lam, vec = primals
    d_matrix, _, _ = tangents
    _, vectors = jnp.linalg.eig(matrix)
    i = _pick_mode(vectors, vec)
    left = left_eigenvectors(vectors, i[None])[0]
    return lam, left @ (d_matrix.astype(vectors.dtype) @ vectors[:, i])


def _lowest_crossing(curves: VGCurves, vmax: Array):
    """Lowest upward zero crossing of ``g`` in speed over all modes and grid intervals.

    Returns ``(found, j, mode, speed_estimate)``: the crossing lies between
    ``k[j]`` and ``k[j + 1]`` on column ``mode``.
    """
    u, g = curves.speed, curves.damping
    u0, u1, g0, g1 = u[:-1], u[1:], g[:-1], g[1:]
    finite = jnp.isfinite(u0) & jnp.isfinite(u1) & jnp.isfinite(g0) & jnp.isfinite(g1)
    # A neutral point: g changes sign between neighbouring k on one mode. Where the
    # branch's speed U(k) folds back (coupled modes), g can rise through 0 while U
    # decreases along the branch, so the direction of U is not required: the
    # lowest neutral point is the onset (a recovery needs an earlier onset, which
    # is lower, or a mode unstable from the lowest speed, which is flagged).
    sign_change = ((g0 <= 0) & (g1 > 0)) | ((g0 > 0) & (g1 <= 0))
    rising = (g1 - g0) * (u1 - u0) > 0
    rising = rising | (g1 > g0)
    denom = jnp.where(g1 != g0, g1 - g0, 1.0)
    estimate = u0 - g0 * (u1 - u0) / denom
    ok = finite & sign_change & rising & (estimate <= vmax) & (estimate > 0)
    score = jnp.where(ok, estimate, jnp.inf)
    flat = jnp.argmin(score)
    j, mode = jnp.unravel_index(flat, score.shape)
    return jnp.any(ok), j, mode, score.ravel()[flat]


def _illinois(fun, lo, hi, f_lo, f_hi, aux_lo, aux_hi, n_iter: int, tol: float):
    """Safeguarded false position (Illinois) for a sign change of ``fun`` in ``[lo, hi]``.

    ``fun(x) -> (f, aux)``. Returns ``(x, aux, converged)`` for the evaluated
    point of smallest ``|f|`` (fixed ``n_iter`` evaluations; converged when
    the bracket shrank below ``tol * |x|`` or ``f`` vanished).
    """
    lo_better = jnp.abs(f_lo) <= jnp.abs(f_hi)
    best = (
        jnp.where(lo_better, lo, hi),
        jnp.where(lo_better, jnp.abs(f_lo), jnp.abs(f_hi)),
        jax.tree_util.tree_map(lambda a, b: jnp.where(lo_better, a, b), aux_lo, aux_hi),
    )

    def body(_, state):
        a, b, fa, fb, side, _, best = state
        x = (a * fb - b * fa) / jnp.where(fb != fa, fb - fa, 1.0)
        x = jnp.where((x > jnp.minimum(a, b)) & (x < jnp.maximum(a, b)), x, 0.5 * (a + b))
        fx, aux = fun(x)
        same_as_a = jnp.sign(fx) == jnp.sign(fa)
        # Replace the end with the same sign; halve the other end's value when the
        # same end is replaced twice in a row (Illinois modification).
        a_new = jnp.where(same_as_a, x, a)
        fa_new = jnp.where(same_as_a, fx, jnp.where(side == -1, 0.5 * fa, fa))
        b_new = jnp.where(same_as_a, b, x)
        fb_new = jnp.where(same_as_a, jnp.where(side == 1, 0.5 * fb, fb), fx)
        side_new = jnp.where(same_as_a, 1, -1)
        done = (jnp.abs(b_new - a_new) <= tol * jnp.abs(x)) | (fx == 0)
        a_new, b_new = jnp.where(fx == 0, x, a_new), jnp.where(fx == 0, x, b_new)
        better = jnp.abs(fx) < best[1]
        best = jax.tree_util.tree_map(
            lambda new, old: jnp.where(better, new, old), (x, jnp.abs(fx), aux), best
        )
        return a_new, b_new, fa_new, fb_new, side_new, done, best

    state = (lo, hi, f_lo, f_hi, jnp.asarray(0), jnp.asarray(False), best)
    *_, done, (x, _, aux) = jax.lax.fori_loop(0, n_iter, body, state)
    return x, aux, done


def _scalar_tangent_solve(g, y):
    slope = g(1.0)
    return y / jnp.where(slope == 0.0, 1.0, slope)


class VGAnalysis(NamedTuple):
    """Full V-g result: the onset, the tracked curves, and per-mode flags.

    Attributes:
        result: :class:`~jaxflutter.flutter.FlutterResult` of the onset (flutter
            from V-g, or divergence from :func:`~jaxflutter.divergence.divergence_speed`
            when it comes first); ``growth_slope`` is ``dg/dU`` of the flutter mode.
        flutter: the V-g flutter crossing alone (``kind`` FLUTTER or NONE).
        flutter_mode: column (index into ``section.dofs``) of the fluttering mode, -1 if none.
        unstable_at_low_speed: ``g > 0`` at the lowest analysed speed, per mode, ``(n_dof,)``.
        divergence_speed: static divergence speed (``inf`` if none).
        curves: the tracked :class:`VGCurves`.
    """

    result: FlutterResult
    flutter: FlutterResult
    flutter_mode: Int[Array, ""]
    unstable_at_low_speed: Bool[Array, " n"]
    divergence_speed: Float[Array, ""]
    curves: VGCurves


def vg_analysis(
    section: Section,
    wake: Wake = "exact",
    vmax: ArrayLike = 5.0,
    options: VGOptions = DEFAULT_VG_OPTIONS,
) -> VGAnalysis:
    """V-g sweep, flutter point and divergence check for one section (jittable, vmappable).

    ``wake`` and ``options`` must be static under ``jit`` (close over them or
    pass them as static arguments). The flutter speed is differentiable in the
    section fields (implicit differentiation of ``g(k) = 0`` of the tracked mode).

    Args:
        section: one section.
        wake: ``"exact"`` (default), a lag approximation, or ``QUASI_STEADY``.
        vmax: upper end of the speed range, ``V / (b omega_alpha)``.
        options: grid and refinement settings.

    Returns:
        :class:`VGAnalysis`.
    """
    vmax = jnp.asarray(vmax, dtype=float)
    curves = vg_curves(section, wake, vmax, options)
    found, j, mode, _ = _lowest_crossing(jax.lax.stop_gradient(curves), vmax)
    ks = curves.reduced_frequency
    k_a, k_b = ks[j], ks[j + 1]
    g_a, g_b = curves.damping[j, mode], curves.damping[j + 1, mode]
    lam_a, lam_b = curves.eigenvalue[j, mode], curves.eigenvalue[j + 1, mode]
    vec_a, vec_b = curves.eigenvector[j, :, mode], curves.eigenvector[j + 1, :, mode]
    held = jax.lax.stop_gradient(section)

    def g_and_mode(k):
        lam, vec = _tracked(held, k, wake, vec_a)
        return jnp.imag(lam) / jnp.real(lam), (lam, vec)

    k_held, (lam_held, vec_held), converged = _illinois(
        g_and_mode,
        jnp.where(found, k_a, 1.0),
        jnp.where(found, k_b, 0.5),
        jnp.where(found, g_a, -1.0),
        jnp.where(found, g_b, 1.0),
        (lam_a, vec_a),
        (lam_b, vec_b),
        options.n_refine,
        options.k_tolerance,
    )
    # Harmless stand-ins where there is no crossing (keeps masked derivatives finite).
    ok = found & (jnp.real(lam_held) > 0)
    k_held = jnp.where(ok, k_held, 1.0)
    lam_held = jnp.where(ok, lam_held, 1.0 + 0j)
    k_held, lam_held, vec_held = jax.lax.stop_gradient((k_held, lam_held, vec_held))

    def g_of_k(k):
        lam = _root_eigenvalue(vg_matrix(section, k, wake), lam_held, vec_held)
        return jnp.imag(lam) / jnp.real(lam)

    k_root = jax.lax.custom_root(g_of_k, k_held, lambda _, x: x, _scalar_tangent_solve)
    lam = _root_eigenvalue(vg_matrix(section, k_root, wake), lam_held, vec_held)
    vector = vec_held
    omega = 1.0 / jnp.sqrt(jnp.real(lam))
    speed = omega / k_root
    # dg/dU along the mode at the crossing (from the bracketing grid points).
    slope = (g_b - g_a) / (curves.speed[j + 1, mode] - curves.speed[j, mode])

    low = curves.damping[0] > 0
    from_rest = jnp.any(low)
    finite = jnp.all(jnp.isfinite(curves.eigenvalue[0]))
    status = status_code(finite, found, converged, from_rest)
    flutter, result, u_div = flutter_then_divergence(
        section, found, speed, omega, k_root, vector, status, slope, vmax
    )
    return VGAnalysis(
        result=result,
        flutter=flutter,
        flutter_mode=jnp.where(found, mode, -1).astype(jnp.int32),
        unstable_at_low_speed=low,
        divergence_speed=u_div,
        curves=curves,
    )


def vg_flutter(
    section: Section,
    wake: Wake = "exact",
    vmax: ArrayLike = 5.0,
    options: VGOptions = DEFAULT_VG_OPTIONS,
    *,
    include_divergence: bool = True,
) -> FlutterResult:
    """Onset of instability by the V-g method (one section; jit/vmap/grad-able).

    Args:
        section: one section.
        wake: ``"exact"`` (Theodorsen), a lag approximation, or ``QUASI_STEADY``.
        vmax: upper end of the speed range, ``V / (b omega_alpha)``.
        options: grid and refinement settings (static).
        include_divergence: when True (default) a static divergence below the
            flutter speed is reported as the onset (``Kind.DIVERGENCE``); when
            False the result is the V-g flutter crossing alone.

    Returns:
        :class:`~jaxflutter.flutter.FlutterResult`: ``speed`` in ``V/(b omega_alpha)``
        (``inf`` if none in range), ``frequency`` in ``omega_alpha``, ``reduced_frequency``
        ``k``, critical ``eigenvector`` over the active dofs.
    """
    analysis = vg_analysis(section, wake, vmax, options)
    return analysis.result if include_divergence else analysis.flutter
