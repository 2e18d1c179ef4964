"""Flutter and divergence onset by the state-space method, differentiable.

The onset speed is the lowest ``U`` in ``(0, vmax]`` where the largest real
part of the state-matrix eigenvalues, ``g(U) = max Re lambda(U)``, rises
through zero. The solve is fixed-cost, so it ``vmap``s without lanes waiting
for each other:

1. bracket: the Routh-Hurwitz test of the characteristic polynomial
   (:mod:`jaxflutter.solve.characteristic`, no ``eig``) on a uniform grid of
   ``n_grid`` speeds; the first unstable grid speed and its predecessor bound
   the lowest crossing (no earlier crossing is skipped unless a whole unstable
   interval fits between two grid speeds: refine ``n_grid`` for narrow humps);
2. refine: ``n_polish`` bisections of the bracket on the same test, then one
   eigen-decomposition at the root confirms it (the Newton correction on
   ``g`` must be negligible), gives the critical eigenvalue, its eigenvectors
   and ``dg/dU``, and takes the last Newton step. ``bracket="eig"`` selects
   the reference pipeline instead: ``eig`` on the grid, bisections and
   safeguarded Newton steps with eigenvector tracking;
3. differentiate: ``jax.lax.custom_root`` applies the implicit function theorem
   at the converged root, ``dU = -(dg/dtheta) / (dg/dU)``, so derivatives do not
   depend on the iterations (eigenvalue derivatives of a simple eigenvalue).

When no crossing exists in range, ``speed`` is ``+inf`` and its derivative is
zero; ``frequency``, ``reduced_frequency`` and ``eigenvector`` are NaN and
``kind`` says ``NONE``. The solve never hides a failure: ``status`` says
whether it converged.
"""

from __future__ import annotations

import enum
import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Complex, Float, Int

from .._checks import check_range
from ..aero.lags import LagApproximation
from ..system import AeroelasticSystem, Model, as_system, check_model
from .characteristic import (
    characteristic_polynomial,
    crossing_eigenvalue_estimate,
    crossing_kinds,
    hurwitz_screen,
    routh_stable,
)
from .divergence import ranks, system_divergence_speeds
from .statespace import (
    StateMatrixCoefficients,
    dominant_eigenpair,
    dominant_eigenvalue,
    dominant_index,
    left_eigenvectors,
    state_matrix,
    state_matrix_coefficients,
)


class _Code(enum.IntEnum):
    """An integer code that also accepts a 0-d array (``Kind(result.kind)``)."""

    @classmethod
    def _missing_(cls, value: object) -> _Code | None:
        if getattr(value, "shape", None) == () and not isinstance(value, jax.core.Tracer):
            number = np.asarray(value)
            if np.issubdtype(number.dtype, np.integer):
                return cls(int(number))
        return None

    @classmethod
    def names(cls, codes: ArrayLike) -> np.ndarray:
        """The member names of an array of codes, same shape (``"?"`` for unknown codes)."""
        lookup = {member.value: member.name for member in cls}
        return np.vectorize(lambda c: lookup.get(int(c), "?"), otypes=[object])(np.asarray(codes))


class Kind(_Code):
    """What happens at the onset speed."""

    NONE = 0
    FLUTTER = 1
    DIVERGENCE = 2


class Status(_Code):
    """Outcome of the root solve."""

    CONVERGED = 0
    NO_CROSSING = 1  #: stable on the whole grid: kind NONE, speed inf
    NOT_CONVERGED = 2  #: bracket found but the refinement did not meet the tolerance
    UNSTABLE_FROM_REST = 3  #: unstable down to U -> 0: speed is where growth exceeds the tolerance
    NON_FINITE = 4  #: NaN or inf in the eigenvalues (bad input under jit)
    INVALID_INPUT = 5  #: finite but physically invalid parameters (e.g. one lane of a vmap)
    NOT_CERTIFIED = 6  #: an onset was found, but no lower crossing could be ruled out


def status_code(
    finite: ArrayLike,
    found: ArrayLike,
    converged: ArrayLike,
    from_rest: ArrayLike,
    certified: ArrayLike = True,
    valid: ArrayLike = True,
) -> Int[Array, ...]:
    """The :class:`Status` of an onset solve from its flags (booleans of any one shape).

    Invalid input wins; then non-finite values; then "unstable from rest" (an
    onset that is not bracketed from below, found or not); then a search
    that could not rule out a lower crossing (``certified`` false: found or
    not, the answer is not trusted); then no crossing; then convergence.
    Shared by the state-space, V-g and p-k solves.
    """
    status = jnp.where(
        ~jnp.asarray(found),
        Status.NO_CROSSING,
        jnp.where(converged, Status.CONVERGED, Status.NOT_CONVERGED),
    )
    status = jnp.where(jnp.asarray(certified), status, Status.NOT_CERTIFIED)
    status = jnp.where(from_rest, Status.UNSTABLE_FROM_REST, status)
    status = jnp.where(jnp.asarray(finite), status, Status.NON_FINITE)
    return jnp.where(jnp.asarray(valid), status, Status.INVALID_INPUT).astype(jnp.int32)


class SolverOptions(NamedTuple):
    """Static settings of the onset solve (hashable, so they can be ``jit``-static).

    Attributes:
        n_grid: speeds of the bracketing grid ``vmax * (1 .. n_grid) / n_grid``.
        n_bisect: eig-based bisections of the grid bracket (``"eig"``).
        n_newton: eig-based refinement steps of the ``"eig"`` bracketing.
        growth_tolerance: ``g = max Re lambda - growth_tolerance`` is the function solved.
        speed_tolerance: relative step size below which the root counts as converged.
        frequency_tolerance: ``|Im lambda|``, relative to the lowest uncoupled
            structural frequency, at or below which the onset is divergence.
        bracket: ``"polynomial"`` (default): the grid and ``n_polish``
            bisections run on the Routh-Hurwitz test of the characteristic
            polynomial (no eig), and one eigen-decomposition confirms the
            root; ``"eig"``: an eig per grid speed, ``n_bisect`` bisections
            and ``n_newton`` eig-based Newton steps (the reference method).
        n_polish: bisections of the grid bracket on the Routh test (``"polynomial"``):
            to ``4e-9`` relative, inside the confirmation's ``1e-7``.
        confirm: how the ``"polynomial"`` bracketing gets the critical eigenvalue at
            the root: ``"reduced"`` (default: null vectors of the ``n_dof x n_dof``
            flutter matrix at the Routh array's estimate, two rounds, and the
            Rayleigh quotient of the state matrix; no eig of the state matrix, and
            for up to four dofs no LAPACK call beyond the estimate's small companion
            eig), ``"inverse"`` (inverse iteration on the full state
            matrix, one complex LU) or ``"eig"`` (one eigen-decomposition).
        n_low: geometric speeds ``(vmax / n_grid) 4^-j``, ``j = 1 .. n_low``, below
            the uniform grid (``"polynomial"``), so an onset far below ``vmax``
            (down to ``1e-10 vmax``) is bracketed to within a factor 4.
        n_dips: dips of the Hurwitz margin (humps of instability narrower than
            a grid step) examined below the first unstable grid speed; more
            dips than this, none unstable, make the status ``NOT_CERTIFIED``.
        n_dip_steps: golden-section steps that search each dip.
        rolled_routh: evaluate the Routh arrays in loops (``"polynomial"``): the same
            arithmetic, compiled in about half the time and run a few times slower on
            batches; for single solves, where compiling dominates (the command line).
        differentiable: give the onset its implicit derivative (``jax.lax.custom_root``).
            ``False`` skips tracing the derivative's rule (a fifth of a single solve's
            trace and lowering, for the command line); differentiating it then raises.
    """

    n_grid: int = 40
    n_bisect: int = 3
    n_newton: int = 16
    growth_tolerance: float = 1e-10
    speed_tolerance: float = 1e-10
    frequency_tolerance: float = 1e-7
    bracket: str = "polynomial"
    n_polish: int = 28
    confirm: str = "reduced"
    n_low: int = 12
    n_dips: int = 2
    n_dip_steps: int = 20
    rolled_routh: bool = False
    differentiable: bool = True


DEFAULT_OPTIONS = SolverOptions()


class FlutterResult(NamedTuple):
    """Onset of instability; every field has the batch shape of the inputs.

    Attributes:
        speed: onset speed ``U = V / (b omega_alpha)``; ``inf`` when none in range.
        frequency: ``omega / omega_alpha`` of the critical eigenvalue (0 for divergence).
        reduced_frequency: ``k = omega b / V``.
        kind: :class:`Kind` code (0 none, 1 flutter, 2 divergence).
        eigenvector: critical mode shape over the active dofs, complex; camber
            scaled to modulus 1 and phase 0 when camber is active, else the
            largest component.
        status: :class:`Status` code.
        growth_slope: ``d(max Re lambda)/dU`` at the onset (> 0 at a true crossing).
    """

    speed: Float[Array, ...]
    frequency: Float[Array, ...]
    reduced_frequency: Float[Array, ...]
    kind: Int[Array, ...]
    eigenvector: Complex[Array, "... n"]
    status: Int[Array, ...]
    growth_slope: Float[Array, ...]

    def summary(self) -> str:
        """One line per onset (a batch: counts by kind and status, and the speed range)."""
        return describe_onset(self, "\n")

    def __repr__(self) -> str:
        return describe_onset(self, None)


def describe_onset(result: FlutterResult, separator: str | None) -> str:
    """Readable text of a :class:`FlutterResult`: ``repr`` (``separator=None``) or a summary.

    Concrete values only: under ``jit`` or ``vmap`` (tracers) it falls back to
    the plain tuple ``repr``.
    """
    fields = tuple(result)
    if any(isinstance(x, jax.core.Tracer) for x in fields):
        return (
            "FlutterResult("
            + ", ".join(
                f"{name}={value!r}" for name, value in zip(result._fields, fields, strict=True)
            )
            + ")"
        )
    kind, status = np.asarray(result.kind), np.asarray(result.status)
    speed = np.asarray(result.speed)
    if kind.shape == ():
        k_name, s_name = Kind(int(kind)).name, Status(int(status)).name
        values = {
            "speed": float(speed),
            "frequency": float(np.asarray(result.frequency)),
            "reduced_frequency": float(np.asarray(result.reduced_frequency)),
            "growth_slope": float(np.asarray(result.growth_slope)),
        }
        if separator is None:
            numbers = ", ".join(f"{name}={value:.10g}" for name, value in values.items())
            return f"FlutterResult(kind={k_name}, status={s_name}, {numbers})"
        if k_name == "NONE":
            return f"no onset in range (status {s_name})"
        return (
            f"{k_name.lower()} at U = V/(b omega_alpha) = {values['speed']:.10g}, "
            f"omega/omega_alpha = {values['frequency']:.6g}, "
            f"k = {values['reduced_frequency']:.6g} (status {s_name})"
        )

    def counts(codes: np.ndarray, enum_type: type[_Code]) -> str:
        names, number = np.unique(enum_type.names(codes), return_counts=True)
        return ", ".join(f"{name} {count}" for name, count in zip(names, number, strict=True))

    finite = speed[np.isfinite(speed)]
    span = f"{finite.min():.6g} to {finite.max():.6g}" if finite.size else "none in range"
    parts = [
        f"shape={kind.shape}",
        f"kind: {counts(kind, Kind)}",
        f"status: {counts(status, Status)}",
        f"speed: {span}",
    ]
    if separator is None:
        return "FlutterResult(" + "; ".join(parts) + ")"
    return separator.join(parts)


# The pieces the onset solve and interval_arrays share, jitted so that a process tracing
# both (the command line's two programs) traces each once: JAX keeps a jitted
# function's trace per argument signature; XLA inlines the calls.
_state_matrix_coefficients = jax.jit(state_matrix_coefficients)
_characteristic_polynomial = jax.jit(characteristic_polynomial, static_argnums=1)
_system_divergence_speeds = jax.jit(system_divergence_speeds)


def speed_grid(vmax: ArrayLike, n_grid: int, n_low: int = 0) -> Float[Array, " n"]:
    """Ascending bracketing grid: ``(vmax / n_grid) 4^-j`` (``j = n_low .. 1``), then
    ``vmax * (1 .. n_grid) / n_grid``; shape ``(n_low + n_grid,)``."""
    vmax = jnp.asarray(vmax, dtype=float)
    low = (vmax / n_grid) * 4.0 ** -np.arange(n_low, 0, -1)
    return jnp.concatenate([low, vmax * jnp.arange(1, n_grid + 1) / n_grid])


def _mode_and_slope(
    model: Model, coefficients: StateMatrixCoefficients, speed: Array
) -> tuple[Array, Array]:
    """Normalised critical mode and ``d(max Re lambda)/dU``, from one eigen-decomposition."""
    speed = jax.lax.stop_gradient(speed)
    _, left, right = dominant_eigenpair(coefficients.at(speed))
    slope = left @ (coefficients.derivative(speed).astype(right.dtype) @ right)
    return normalise_mode(model, right[: model.n_dof]), jnp.real(slope)


def _eigen_steps(
    coefficients: StateMatrixCoefficients, speed: Array, target: Array, tol: float
) -> tuple[Array, Array, Array, Array]:
    """One eigen-decomposition at ``speed``: ``g``, two Newton candidates, the tracked vector.

    ``g = max Re lambda - tol``. The candidates are Newton steps on the real
    part of (i) the eigenvalue whose eigenvector correlates best with
    ``target`` (the mode unstable at the bracket's upper end, followed down
    the bracket) and (ii) the dominant eigenvalue. ``max Re lambda`` has kinks
    where the dominant eigenvalue changes -- a slow lag pole at ``-b_1 U``
    dominates just below many crossings -- so (i) converges where (ii) stalls;
    near divergence, real eigenvalues undergo avoided crossings that confuse
    the tracking, and (ii) converges where (i) does not.
    """
    values, vectors = jnp.linalg.eig(coefficients.at(speed))
    derivative = coefficients.derivative(speed).astype(vectors.dtype)
    tracked = jnp.argmax(jnp.abs(jnp.conj(target) @ vectors))
    dominant = dominant_index(values)
    indices = jnp.stack([tracked, dominant])
    lefts = left_eigenvectors(vectors, indices)
    slopes = jnp.real(jnp.einsum("km,mn,nk->k", lefts, derivative, vectors[:, indices]))
    residuals = jnp.real(values[indices]) - tol
    steps = speed - residuals / jnp.where(slopes != 0.0, slopes, jnp.nan)
    return residuals[1], steps[0], steps[1], vectors[:, tracked]


#: Growth rate treated as round-off when deciding "unstable from rest".
_ROUND_OFF_GROWTH = 1e-13


def _bracket_and_refine(
    coefficients: StateMatrixCoefficients,
    static_divergence: Array,
    vmax,
    options: SolverOptions,
):
    """Lowest root of ``g(U) = max Re lambda - tol`` in ``(0, vmax]``.

    ``static_divergence`` holds the speeds where ``K - U^2 Q(0)`` is singular:
    a real eigenvalue can only cross zero there, so a refinement that homes in
    on one of them (slowly: a lag pole at ``-b_1 U`` crowds the origin there)
    is snapped to it.

    Returns ``(root, flags)`` with flags ``(found, converged, from_rest, finite)``.
    """
    tol = options.growth_tolerance

    def growth(u):
        return jnp.max(jnp.real(jnp.linalg.eigvals(coefficients.at(u)))) - tol

    grid = speed_grid(vmax, options.n_grid)
    values = jax.vmap(growth)(grid)
    finite = jnp.all(jnp.isfinite(values))
    unstable = values > 0.0
    found = jnp.any(unstable)
    first = jnp.argmax(unstable)
    previous = jnp.maximum(first - 1, 0)
    lo = jnp.where(first > 0, grid[previous], 0.0)
    g_lo = jnp.where(first > 0, values[previous], -tol)
    hi, g_hi = grid[first], values[first]

    def bisect(_, state):
        lo, g_lo, hi, g_hi = state
        mid = 0.5 * (lo + hi)
        g_mid = growth(mid)
        up = g_mid > 0.0
        return (
            jnp.where(up, lo, mid),
            jnp.where(up, g_lo, g_mid),
            jnp.where(up, mid, hi),
            jnp.where(up, g_mid, g_hi),
        )

    def false_position(lo, g_lo, hi, g_hi):
        return (lo * g_hi - hi * g_lo) / (g_hi - g_lo)

    def newton(_, state):
        lo, g_lo, hi, g_hi, x, target, _, _, stale = state
        width = hi - lo
        g_x, tracked_step, dominant_step, target = _eigen_steps(coefficients, x, target, tol)
        up = g_x > 0.0
        # Illinois: halve the weight of an end that survives twice in a row, so
        # false position does not stall on a convex or concave stretch.
        stale = jnp.where(up, jnp.minimum(stale, 0) - 1, jnp.maximum(stale, 0) + 1)
        g_lo = jnp.where(up, jnp.where(stale <= -2, 0.5 * g_lo, g_lo), g_x)
        g_hi = jnp.where(up, g_x, jnp.where(stale >= 2, 0.5 * g_hi, g_hi))
        lo, hi = jnp.where(up, lo, x), jnp.where(up, x, hi)

        def inside(step):
            # Inclusive: once Newton has converged, the iterate is an end of the
            # bracket and the next (tiny) step lands on it.
            return (step >= lo) & (step <= hi)

        # False position crawls along a plateau of g (the lag pole): when the
        # bracket did not halve, bisect instead.
        halved = hi - lo <= 0.5 * width
        fallback = jnp.where(halved, false_position(lo, g_lo, hi, g_hi), 0.5 * (lo + hi))
        x_new = jnp.where(
            inside(tracked_step),
            tracked_step,
            jnp.where(inside(dominant_step), dominant_step, fallback),
        )
        return lo, g_lo, hi, g_hi, x_new, target, g_x, x, stale

    # The mode unstable at the bracket's upper end is the one to follow down.
    hi_values, hi_vectors = jnp.linalg.eig(coefficients.at(hi))
    target = hi_vectors[:, dominant_index(hi_values)]
    # A few bisections first: far from the root g can be strongly curved (an
    # avoided crossing of real eigenvalues before divergence).
    lo, g_lo, hi, g_hi = jax.lax.fori_loop(0, options.n_bisect, bisect, (lo, g_lo, hi, g_hi))
    x0 = false_position(lo, g_lo, hi, g_hi)
    state = (lo, g_lo, hi, g_hi, x0, target, jnp.inf, x0, jnp.asarray(0))
    lo, _, hi, _, x_next, _, g_last, x_last, _ = jax.lax.fori_loop(
        0, options.n_newton, newton, state
    )
    # x_last is the last evaluated point, with residual g_last; x_next is one
    # step further and more accurate once converged.
    step_size = jnp.abs(x_next - x_last)
    small_step = step_size <= options.speed_tolerance * jnp.maximum(1.0, x_last)
    narrow = hi - lo <= options.speed_tolerance * jnp.maximum(1.0, hi)
    converged = small_step | narrow | (jnp.abs(g_last) <= 1e-3 * tol)
    root = jnp.where(small_step, x_next, jnp.where(narrow, 0.5 * (lo + hi), x_last))
    nearest = static_divergence[jnp.argmin(jnp.abs(static_divergence - root))]
    # ... provided nothing is unstable just below it (else the crossing is flutter).
    stable_below = growth(nearest * (1.0 - 1e-9)) <= 0.0
    snap = (jnp.abs(nearest - root) <= 1e-4 * root) & (jnp.abs(g_last) <= 1e-3) & stable_below
    root = jnp.where(snap, nearest, root)
    converged = converged | snap
    # Unstable from rest: growth is already positive (above round-off) well below
    # the root, i.e. the onset reported is only where growth exceeds `tol`.
    at_rest = jnp.max(jnp.real(jnp.linalg.eigvals(coefficients.at(root / 8.0))))
    from_rest = found & (first == 0) & (at_rest > _ROUND_OFF_GROWTH)
    root = jnp.where(found, root, vmax)
    # custom_root's aux must be float (its JVP gives aux a tangent of its dtype).
    return root, jnp.stack([found, converged, from_rest, finite]).astype(float)


def _serialised(value, *after):
    """``value`` (a pytree of arrays), made to depend on the arrays ``after``.

    jaxlib's CPU LAPACK kernels split a vmapped batch over the intra-op thread
    pool and block until the pieces finish; when XLA runs two independent such
    calls at once, each can hold a pool thread while waiting for pieces that
    need the other (observed: a deadlock on a 2-core machine, two concurrent
    batched ``trsm``). XLA's CPU runtime orders work by buffer use, so an
    optimisation barrier is not enough: the dependency is a real (zero-valued)
    arithmetic one, which keeps the LAPACK calls of the solve one at a time.
    """
    # min(|x|, 0) is 0 for any x but NaN, including inf (inf * 0 would be NaN).
    tie = sum(jnp.minimum(jnp.abs(jnp.ravel(d)[0]), 0.0) for d in jax.tree_util.tree_leaves(after))
    return jax.tree_util.tree_map(lambda v: v + tie.astype(v.dtype), value)


def _eigen_confirm(
    coefficients: StateMatrixCoefficients, speed: Array
) -> tuple[Array, Array, Array, Array]:
    """Dominant eigenvalue of ``A(U)``, ``dlambda/dU = u^T A'(U) v``, left ``u`` and right ``v``."""
    value, left, right = dominant_eigenpair(coefficients.at(speed))
    d_lambda = left @ (coefficients.derivative(speed).astype(right.dtype) @ right)
    return value, d_lambda, left, right


def _inverse_iteration_confirm(
    coefficients: StateMatrixCoefficients, chi: Array, speed: Array, tol: float, kinds=(True, True)
) -> tuple[Array, Array, Array, Array]:
    """As :func:`_eigen_confirm` at a speed next to a crossing, by inverse iteration (no eig).

    The shift ``mu`` is the eigenvalue on the line ``Re lambda = tol`` that the
    Routh array gives (:func:`~jaxflutter.solve.characteristic.crossing_eigenvalue_estimate`);
    two steps of inverse iteration with one complex LU of ``A(U) - mu I`` give
    the right and left eigenvectors, the two-sided Rayleigh quotient the
    eigenvalue, and ``u^T A'(U) v`` its speed derivative. Matmuls and
    triangular solves only, so it vectorises on any device.
    """
    # Off the real axis by 1e-9 (relative): at a divergence speed the estimate
    # can be the (real) eigenvalue to the last bit, and the LU exactly singular.
    mu = crossing_eigenvalue_estimate(chi, speed, tol, *kinds)
    mu = mu + 1e-9j * (1.0 + jnp.abs(mu))
    matrix, mu = _serialised((coefficients.at(speed).astype(complex), mu), chi)
    n = matrix.shape[0]
    factors = jax.scipy.linalg.lu_factor(matrix - mu * jnp.eye(n, dtype=complex))
    right, left = _two_sided_inverse_iteration(factors, n, complex)
    left = left / (left @ right)
    value = left @ (matrix @ right)
    d_lambda = left @ (coefficients.derivative(speed).astype(complex) @ right)
    return value, d_lambda, left, right


def _null_vectors(matrix: Array) -> tuple[Array, Array]:
    """Right and left null vectors ``(v, u)`` of an ``n x n`` matrix of rank ``n - 1``.

    For ``n <= 4`` they are the largest column and row of the adjugate (its
    cofactors, written out): elementwise arithmetic, exact at a singular
    matrix, and no LAPACK call (which under ``vmap`` costs more than the rest
    of the confirmation). Larger ``n``: two steps of inverse iteration with one
    LU, nudged off exact singularity.
    """
    n = matrix.shape[0]
    if n == 1:
        one = jnp.ones(1, matrix.dtype)
        return one, one

    def largest(candidates: Array) -> Array:
        return candidates[jnp.argmax(jnp.sum(jnp.abs(candidates) ** 2, axis=1))]

    if n <= _MAX_COFACTOR_DOF:
        cofactors = _cofactors(matrix)
        # The columns of adj = cofactors^T solve M v = 0, its rows u^T M = 0.
        return largest(cofactors), largest(cofactors.T)
    scale = jnp.max(jnp.abs(matrix))
    factors = jax.scipy.linalg.lu_factor(matrix + 1e-14 * scale * jnp.eye(n, dtype=matrix.dtype))
    return _two_sided_inverse_iteration(factors, n, matrix.dtype)


#: Largest flutter-matrix size whose null vectors come from written-out cofactors.
_MAX_COFACTOR_DOF = 4


def _cofactors(matrix: Array) -> Array:
    """``C[i, j] = (-1)^(i + j) det(matrix without row i and column j)``, by Laplace
    expansion written out (for a handful of rows: every product an elementwise op)."""
    n = matrix.shape[0]
    memo: dict[tuple[tuple[int, ...], tuple[int, ...]], Array] = {}

    def det(rows: tuple[int, ...], cols: tuple[int, ...]) -> Array:
        if len(rows) == 1:
            return matrix[rows[0], cols[0]]
        if (rows, cols) not in memo:
            terms = [
                matrix[rows[0], c] * det(rows[1:], cols[:k] + cols[k + 1 :])
                for k, c in enumerate(cols)
            ]
            total = terms[0]
            for k, term in enumerate(terms[1:], start=1):
                total = total - term if k % 2 else total + term
            memo[rows, cols] = total
        return memo[rows, cols]

    def without(i: int) -> tuple[int, ...]:
        return tuple(k for k in range(n) if k != i)

    return jnp.stack(
        [
            jnp.stack([det(without(i), without(j)) * (-1) ** (i + j) for j in range(n)])
            for i in range(n)
        ]
    )


def _two_sided_inverse_iteration(factors, n: int, dtype) -> tuple[Array, Array]:
    """Two steps of inverse iteration from ``ones`` with an LU (``lu_factor``) of a nearly
    singular matrix: unit right and left vectors, the solves kept one at a time."""
    right = left = jnp.ones(n, dtype)
    for _ in range(2):
        right = jax.scipy.linalg.lu_solve(factors, right)
        right = right / jnp.linalg.norm(right)
        left = _serialised(left, right)
        left = jax.scipy.linalg.lu_solve(factors, left, trans=1)
        left = left / jnp.linalg.norm(left)
        right = _serialised(right, left)
    return right, left


def _reduced_confirm(
    coefficients: StateMatrixCoefficients,
    chi: Array,
    n_dof: int,
    speed: Array,
    tol: float,
    kinds=(True, True),
) -> tuple[Array, Array, Array, Array]:
    """As :func:`_eigen_confirm` at a speed next to a crossing, from the ``n_dof x n_dof`` problem.

    With ``X = [q, v, x]`` and ``A = [[0, I, 0], [A_vq, A_vv, A_vx], [A_xq,
    A_xv, diag(a)]]`` (the lag states are driven by the motion and decay
    independently), ``A X = lambda X`` reduces to ``F(lambda) q = 0`` with

        F(lambda) = A_vq + lambda A_vv + A_vx diag(1 / (lambda - a)) (A_xq + lambda A_xv)
                    - lambda^2 I,

    ``v = lambda q``, ``x = diag(1 / (lambda - a)) (A_xq + lambda A_xv) q``, and
    the left eigenvector likewise from ``u_v^T F(lambda) = 0``. Starting from
    the Routh array's estimate of the eigenvalue on the line ``Re lambda =
    tol`` (:func:`~jaxflutter.solve.characteristic.crossing_eigenvalue_estimate`),
    two rounds of null vectors of ``F`` and the two-sided Rayleigh quotient
    ``u^T A(U) v / u^T v`` of the full state matrix give the eigenvalue (each
    round squares the error), and ``u^T A'(U) v`` its speed derivative. The
    quotient is formed with ``A(U)`` itself, so the Newton check that follows
    tests the polynomial's bracket against the state matrix.
    """
    n = n_dof

    def refine(_, state):
        matrix, value, _, _ = state
        a_vq, a_vv = matrix[n : 2 * n, :n], matrix[n : 2 * n, n : 2 * n]
        a_vx, a_xq, a_xv = (
            matrix[n : 2 * n, 2 * n :],
            matrix[2 * n :, :n],
            matrix[2 * n :, n : 2 * n],
        )
        resolvent = 1.0 / (value - jnp.diagonal(matrix[2 * n :, 2 * n :]))
        lag_drive = resolvent[:, None] * (a_xq + value * a_xv)
        flutter_matrix = (
            a_vq
            + value * a_vv
            + jnp.sum(a_vx[:, :, None] * lag_drive[None, :, :], axis=1)
            - value**2 * jnp.eye(n)
        )
        q, u_v = _null_vectors(flutter_matrix)
        right = jnp.concatenate([q, value * q, _times(lag_drive, q)])
        u_x = _times(a_vx.T, u_v) * resolvent
        left = jnp.concatenate([value * u_v - _times(a_vv.T, u_v) - _times(a_xv.T, u_x), u_v, u_x])
        right = right / jnp.sqrt(jnp.sum(jnp.abs(right) ** 2))
        left = left / jnp.sum(left * right)
        return matrix, jnp.sum(left * _times(matrix, right)), left, right

    # A loop, not two unrolled rounds: its carry is materialised, where XLA would
    # otherwise fuse (recompute) the speed and the state matrix, down to the
    # section's fields and validity checks, into every entry of F and its adjugate.
    matrix = coefficients.at(speed)
    estimate = crossing_eigenvalue_estimate(chi, speed, tol, *kinds)
    vector = jnp.zeros(matrix.shape[0], complex)
    _, value, left, right = jax.lax.fori_loop(0, 2, refine, (matrix, estimate, vector, vector))
    d_lambda = jnp.sum(left * _times(coefficients.derivative(speed), right))
    return value, d_lambda, left, right


def _times(matrix: Array, vector: Array) -> Array:
    """``matrix @ vector`` as a broadcast product and sum: XLA fuses it, while a batched
    small ``dot`` under ``vmap`` is a call per matrix on the CPU."""
    return jnp.sum(matrix * vector[None, :], axis=-1)


#: Largest Newton correction (relative) at which the eig confirmation accepts
#: the Routh bracket; one Newton step from there leaves an error ~1e-16.
_CONFIRM_TOLERANCE = 1e-7


#: Relative offset of the grid speeds placed either side of each static divergence speed.
_DIVERGENCE_OFFSET = 1e-6


def screening_grid(
    vmax: ArrayLike, static_divergence: Array, options: SolverOptions
) -> Float[Array, " n"]:
    """Ascending speeds of the Routh screening: :func:`speed_grid` and speeds near divergence.

    A real eigenvalue can only cross zero at a static divergence speed ``U_D``
    (where ``chi(0, U) = 0``), so testing both sides ``U_D (1 -+ 1e-6)`` of
    each one in range catches a real root that crosses and returns between
    two grid speeds. On the approach to the lowest ``U_D`` the Hurwitz margin
    falls steeply and can hide the dip of a flutter hump from the grid
    cell's ends, so ``U_D (1 - 0.1 / 2^j)``, ``j = 0 .. 3``, are tested too.
    Shape ``(n_low + n_grid + 2 n_dof + 4,)``.
    """
    vmax = jnp.asarray(vmax, dtype=float)
    inside = jnp.where(static_divergence <= vmax, static_divergence, vmax)
    approach = inside[0] * (1.0 - 0.1 * 2.0 ** -np.arange(4))
    extra = jnp.concatenate(
        [
            inside * (1.0 - _DIVERGENCE_OFFSET),
            jnp.minimum(inside * (1.0 + _DIVERGENCE_OFFSET), vmax),
            approach,
        ]
    )
    return _merge_sorted(speed_grid(vmax, options.n_grid, options.n_low), extra)


def _merge_sorted(ascending: Array, extra: Array) -> Array:
    """``sort(concatenate([ascending, extra]))`` for an ascending array and a few extras.

    By counting comparisons (``O(n m)`` for ``m`` extras) and one scatter: a
    general sort under ``vmap`` costs several times the Routh screening itself.
    """
    n, m = ascending.shape[0], extra.shape[0]
    # Rank of each extra among the extras, then among all.
    extra_position = ranks(extra) + jnp.sum(ascending[None, :] <= extra[:, None], axis=1)
    base_position = jnp.arange(n) + jnp.sum(extra[None, :] < ascending[:, None], axis=1)
    out = jnp.zeros(n + m, dtype=ascending.dtype)
    return out.at[base_position].set(ascending).at[extra_position].set(extra)


#: The golden-section ratio, by which each step of the dip search shrinks its interval.
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


#: Least turn of the margin's slope across a cell, ``(h'(b) - h'(a)) (b - a)``, for a dip to be
#: searched; a crossing pair alone turns it by 8 or more.
_DIP_BEND = 0.5


def _dips(grid: Array, stable: Array, margin: Array, slope: Array) -> Array:
    """Grid cells ``[U_i, U_i+1]`` between stable speeds that may hold an interior minimum of ``h``.

    From the values and slopes at the two ends: ``h`` falls at the left end
    and rises at the right; or falls at the left and the right end is no
    lower; or rises at the right and the left end is no lower (each proves a
    minimum); or the cubic Hermite interpolant of the ends dips below both of
    them (a dip whose far side a trend of ``h`` hides, e.g. ``h`` falling
    steeply at the left and flat at the right). Of these, only cells across
    which ``h'`` turns by at least ``0.5 / width`` are dips: two zeros of
    ``Delta_{m-1}`` inside (a crossing and its recovery) turn it by at least
    ``8 / width``, while a mode's smooth least-damping minimum far from the
    line turns it by orders of magnitude less. Shape ``(n - 1,)``.
    """
    falls_left, rises_right = slope[:-1] < 0, slope[1:] > 0
    left, right = margin[:-1], margin[1:]
    width = grid[1:] - grid[:-1]
    t = jnp.linspace(0.1, 0.9, 9)[:, None]
    hermite = (
        (2 * t**3 - 3 * t**2 + 1) * left
        + (t**3 - 2 * t**2 + t) * width * slope[:-1]
        + (-2 * t**3 + 3 * t**2) * right
        + (t**3 - t**2) * width * slope[1:]
    )
    interior = (
        (falls_left & rises_right)
        | (falls_left & (right >= left))
        | (rises_right & (left >= right))
        | (jnp.min(hermite, axis=0) < jnp.minimum(left, right))
    )
    # Two zeros of Delta_{m-1} at U_0, U_1 inside the cell add
    # 1/(b - U) + 1/(U - a) >= 4 / width each to h'(b) - h'(a); a smooth minimum
    # (a mode's least damping, far from the line) turns h' by far less.
    bends = (slope[1:] - slope[:-1]) * width >= _DIP_BEND
    # A cell of zero width (a divergence speed's node on a grid speed) has no interior.
    return stable[:-1] & stable[1:] & interior & bends & (width > 0)


def _search_dips(
    chi: Array, lo: Array, hi: Array, tol: float, n_lag: int, n_steps: int, rolled: bool
) -> Array:
    """Lowest Routh-unstable trial speed of a golden-section search of ``h`` on each ``[lo, hi]``.

    The search heads for the bottom of the dip (where the pair comes closest
    to the line) or a zero of ``Delta_{m-1}`` (where it crosses); ``inf``
    where every trial speed was stable. Any shape of ``lo``, ``hi``.
    """

    def golden(_, state):
        lo, hi, left, right, h_left, h_right, hit = state
        # Keep the side of the lower margin; one new trial speed per step.
        low_left = h_left <= h_right
        lo, hi = jnp.where(low_left, lo, left), jnp.where(low_left, right, hi)
        trial = jnp.where(low_left, hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo))
        stable_trial, h_trial = hurwitz_screen(chi, trial, tol, n_lag, rolled=rolled)
        hit = jnp.where(~stable_trial, jnp.minimum(hit, trial), hit)
        left, right = jnp.where(low_left, trial, right), jnp.where(low_left, left, trial)
        h_left, h_right = (
            jnp.where(low_left, h_trial, h_right),
            jnp.where(low_left, h_left, h_trial),
        )
        return lo, hi, left, right, h_left, h_right, hit

    left, right = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
    stable_ends, h_ends = hurwitz_screen(chi, jnp.stack([left, right]), tol, n_lag, rolled=rolled)
    hit = jnp.min(jnp.where(stable_ends, jnp.inf, jnp.stack([left, right])), axis=0)
    state = (lo, hi, left, right, h_ends[0], h_ends[1], hit)
    return jax.lax.fori_loop(0, n_steps, golden, state)[-1]


def _lowest_bracket(chi: Array, grid: Array, tol: float, n_lag: int, options: SolverOptions):
    """``(lo, hi, found, first, certified)``: the lowest stable-to-unstable bracket on ``grid``.

    A crossing pair makes the Hurwitz margin ``h`` of
    :func:`~jaxflutter.solve.characteristic.hurwitz_screen` fall to ``-inf``, so a
    hump of instability that opens and closes between two stable grid speeds
    lies in a dip of ``h``: a grid cell with an interior minimum of ``h``
    (:func:`_dips`). The ``n_dips`` lowest such cells below the first
    unstable grid speed are searched (:func:`_search_dips`), every trial speed
    Routh-tested. ``certified`` is false when more dips than were examined
    lie below the onset and none of those examined was unstable.
    """
    # Half the grid at a time: one speed per step pays XLA's per-kernel cost
    # 60 times over (each Routh entry is its own small kernel under vmap), the
    # whole grid at once makes the batch's arrays spill from cache.
    stable, margin, slope = jax.lax.map(
        lambda u: hurwitz_screen(chi, u, tol, n_lag, slope=True, rolled=options.rolled_routh),
        grid,
        batch_size=-(-grid.shape[0] // 2),
    )
    n = grid.shape[0]
    found_grid = jnp.any(~stable)
    first = jnp.where(found_grid, jnp.argmax(~stable), n)
    cell = jnp.arange(n - 1)
    dip = _dips(grid, stable, margin, slope) & (cell + 1 < first)
    # The lowest n_dips cells with a dip (a sort under vmap costs more than the rest).
    lowest_cells = []
    remaining = dip
    for _ in range(options.n_dips):
        lowest = jnp.where(jnp.any(remaining), jnp.argmax(remaining), n - 2)
        lowest_cells.append(lowest)
        remaining = remaining & (cell != lowest)
    cells = jnp.stack(lowest_cells)
    hit = _search_dips(
        chi, grid[cells], grid[cells + 1], tol, n_lag, options.n_dip_steps, options.rolled_routh
    )
    hump = dip[cells] & jnp.isfinite(hit)
    k = jnp.argmax(hump)
    any_hump = jnp.any(hump)
    certified = any_hump | (jnp.sum(dip) <= options.n_dips)
    top = jnp.minimum(first, n - 1)
    lo = jnp.where(any_hump, grid[cells[k]], grid[jnp.maximum(top - 1, 0)])
    hi = jnp.where(any_hump, hit[k], grid[top])
    first = jnp.where(any_hump, cells[k] + 1, first)
    return lo, hi, found_grid | any_hump, first, certified


def _polynomial_bracket_and_refine(
    coefficients: StateMatrixCoefficients,
    static_divergence: Array,
    n_dof: int,
    poles: Array,
    frequency_scale: Array,
    vmax,
    options: SolverOptions,
):
    """Lowest root of ``g(U) = max Re lambda - tol`` in ``(0, vmax]``; no eig.

    1. Routh test (:func:`~jaxflutter.solve.characteristic.routh_stable`) on the
       :func:`screening_grid` (geometric below ``vmax / n_grid``, uniform
       above, both sides of every static divergence speed), and a search of
       the dips of the Hurwitz margin for humps narrower than a grid step
       (:func:`_lowest_bracket`): a stable lower end and an unstable upper
       end of the lowest crossing; when the lowest grid speed is already
       unstable, the lower end is 1/64 of it, or 1/4096; if both are unstable
       the onset is not bracketed and the section is unstable from rest;
    2. ``n_polish`` bisections of that bracket on the Routh test;
    3. the confirmation (``options.confirm``) at the unstable end: the Newton
       correction ``-g / g'`` must be below ``1e-7`` (relative), and the step
       is taken; a real critical root next to a static divergence speed is
       snapped to it (``g`` is flat there: a slow lag root crowds the origin).
       Otherwise the status is ``NOT_CONVERGED``, never a silent guess.

    Returns ``(root, flags, held)``: flags ``(found, converged, from_rest,
    finite, certified)`` as floats (``custom_root``'s aux gets a tangent),
    ``held`` the real and imaginary parts of ``(lambda(root), dlambda/dU,
    left, right)``, ``lambda(root)`` extrapolated to first order over the
    final step.
    """
    tol, rolled = options.growth_tolerance, options.rolled_routh
    n_lag = poles.shape[0]
    vmax = jnp.asarray(vmax, dtype=float)
    chi = _characteristic_polynomial(coefficients, n_dof, poles)
    grid = screening_grid(vmax, static_divergence, options)
    grid_lo, grid_hi, found, first, certified = _lowest_bracket(chi, grid, tol, n_lag, options)
    low = [grid_hi / 64.0, grid_hi / 4096.0]
    low_stable = [routh_stable(chi, u, tol, rolled) for u in low]
    at_bottom = found & (first == 0)
    grid_lo = jnp.where(at_bottom, jnp.where(low_stable[0], low[0], low[1]), grid_lo)
    unbracketed = at_bottom & ~low_stable[0] & ~low_stable[1]

    def bisect(_, bracket):
        lo, hi = bracket
        mid = 0.5 * (lo + hi)
        stable = routh_stable(chi, mid, tol, rolled)
        return jnp.where(stable, mid, lo), jnp.where(stable, hi, mid)

    lo, hi = jax.lax.fori_loop(0, options.n_polish, bisect, (grid_lo, grid_hi))
    active = found & ~unbracketed
    x = jnp.where(active, hi, jnp.where(unbracketed, grid_lo, vmax))
    kinds = crossing_kinds(chi, lo, hi, tol, rolled)
    if options.confirm == "reduced":
        value, d_lambda, left, right = _reduced_confirm(coefficients, chi, n_dof, x, tol, kinds)
    elif options.confirm == "inverse":
        value, d_lambda, left, right = _inverse_iteration_confirm(coefficients, chi, x, tol, kinds)
    else:
        value, d_lambda, left, right = _eigen_confirm(coefficients, _serialised(x, chi))
    g, slope = jnp.real(value) - tol, jnp.real(d_lambda)
    step = -g / jnp.where(slope != 0, slope, 1.0)
    scale = jnp.maximum(x, options.speed_tolerance)
    consistent = (slope != 0) & (jnp.abs(step) <= _CONFIRM_TOLERANCE * scale)
    nearest = static_divergence[jnp.argmin(jnp.abs(static_divergence - x))]
    snap = (
        (jnp.abs(jnp.imag(value)) <= options.frequency_tolerance * frequency_scale)
        & (jnp.abs(nearest - x) <= 1e-4 * x)
        & routh_stable(chi, nearest * (1.0 - 1e-9), tol, rolled)
    )
    # Where g is nearly flat in U (very low speed) the growth rate at the
    # tolerance to within 1e-3 of it is as good a test as the step.
    flat = jnp.abs(g) <= 1e-3 * tol
    converged = snap | consistent | flat
    root = jnp.where(snap, nearest, jnp.where(consistent, x + step, x))
    root = jnp.where(active, root, x)
    # Unstable from rest: growth is above round-off already at 1/8 of the
    # onset, i.e. the onset reported is only where growth exceeds `tol`, not
    # a crossing.
    from_rest = unbracketed | (found & ~routh_stable(chi, root / 8.0, _ROUND_OFF_GROWTH, rolled))
    finite = jnp.all(jnp.isfinite(chi)) & (~active | jnp.isfinite(value))
    value = value + d_lambda * (root - x)
    root = jnp.where(found, root, vmax)
    flags = jnp.stack([found, converged, from_rest, finite, certified]).astype(float)
    parts = (value, d_lambda, left, right)
    return root, flags, tuple(t for z in parts for t in (jnp.real(z), jnp.imag(z)))


@jax.custom_jvp
def _held_eigenvalue(matrix: Array, value: Array, left: Array, right: Array) -> Array:
    """An eigenvalue of ``matrix`` computed elsewhere (``value``, with its eigenvectors).

    Differentiates like :func:`~jaxflutter.solve.statespace.dominant_eigenvalue`
    (``dlambda = u^T dA v``) without decomposing ``matrix`` again.
    """
    return value


@_held_eigenvalue.defjvp
def _held_eigenvalue_jvp(primals, tangents):
    _, value, left, right = primals
    return value, left @ (tangents[0].astype(right.dtype) @ right)


@jax.custom_jvp
def _underivable(inputs):
    """``inputs`` unchanged; differentiating through it raises (``differentiable=False``)."""
    return inputs


@_underivable.defjvp
def _underivable_jvp(primals, tangents):
    raise ValueError(
        "options: this onset solve has differentiable=False; use SolverOptions with "
        "differentiable=True (the default) to differentiate it"
    )


def _scalar_tangent_solve(g, y):
    slope = g(1.0)
    return y / jnp.where(slope == 0.0, 1.0, slope)


#: Largest ``vmax`` accepted: the screening grid reaches down to ``1e-10 vmax``
#: and the characteristic polynomial holds ``U^(2 n)``, which must not overflow.
MAX_VMAX = 1e8

#: Most dofs the closed-form characteristic polynomial (the certified search) handles.
MAX_CERTIFIED_DOF = 8


def _check_inputs(model: Model, vmax: ArrayLike) -> None:
    """Concrete-value checks at the API boundary (traced values pass through)."""
    check_model(model)
    check_range("vmax", vmax, 0.0, MAX_VMAX, high_open=False)
    model.validate()


def certifiable(system: AeroelasticSystem) -> bool:
    """Whether the certified (characteristic-polynomial) onset search applies to ``system``.

    It needs the closed-form characteristic polynomial: at most
    :data:`MAX_CERTIFIED_DOF` dofs and one wake channel. Other systems are
    solved by eig on a grid, and their status is ``NOT_CERTIFIED`` (an onset
    between grid speeds, a narrow hump, cannot be ruled out).
    """
    return system.n_dof <= MAX_CERTIFIED_DOF and system.n_channels == 1


class _Onset(NamedTuple):
    """What :func:`_onset` found, and what it built on the way that its callers reuse.

    ``held`` is the eigen-data of the polynomial path (or None);
    ``coefficients`` the (differentiable) state matrix of the model's system;
    ``frequency_scale`` the system's (held) frequency scale.
    """

    speed: Array
    status: Array
    held: tuple | None
    static_divergence: Array
    coefficients: StateMatrixCoefficients
    frequency_scale: Array


def _onset(
    model: Model,
    lags: LagApproximation,
    vmax: ArrayLike,
    options: SolverOptions,
) -> _Onset:
    """The onset solve of one model (no input checks): see :class:`_Onset`."""
    if options.bracket not in ("polynomial", "eig"):
        raise ValueError(f"bracket must be 'polynomial' or 'eig', got {options.bracket!r}")
    if options.confirm not in ("reduced", "inverse", "eig"):
        raise ValueError(f"confirm must be 'reduced', 'inverse' or 'eig', got {options.confirm!r}")
    if options.n_dips < 1:
        raise ValueError(f"n_dips must be >= 1, got {options.n_dips}")
    if not options.differentiable:
        model, lags, vmax = _underivable((model, lags, vmax))
    vmax_given = vmax = jnp.asarray(vmax, dtype=float)
    system = as_system(model)
    valid = model.valid_mask() & (vmax > 0.0) & (vmax <= MAX_VMAX)
    # An invalid lane's result is masked below; a finite stand-in vmax keeps its
    # grid finite (lanes of a vmap never mix, so it cannot poison the others).
    vmax = jnp.where(valid, vmax, 1.0)
    coefficients = _state_matrix_coefficients(system, lags)

    def g(speed):
        return jnp.real(dominant_eigenvalue(coefficients.at(speed))) - options.growth_tolerance

    held_coefficients = jax.lax.stop_gradient(coefficients)
    # Sequenced after the coefficients (their mass-matrix inverse is a LAPACK call too).
    static_divergence = jax.lax.stop_gradient(
        _system_divergence_speeds(_serialised(system, held_coefficients))
    )
    held_coefficients = _serialised(held_coefficients, static_divergence)
    frequency_scale = jax.lax.stop_gradient(system.frequency_scale)
    if options.bracket == "eig" or not certifiable(system):
        # The eig bracketing is the reference method where the certified search
        # applies; elsewhere it is all there is, and says so in the status.
        certified = jnp.ones(1) if certifiable(system) else jnp.zeros(1)

        def solve(_, __):
            root, flags = _bracket_and_refine(held_coefficients, static_divergence, vmax, options)
            return root, (jnp.concatenate([flags, certified]), None)

    else:

        def solve(_, __):
            root, flags, held = _polynomial_bracket_and_refine(
                held_coefficients,
                static_divergence,
                system.n_dof,
                jax.lax.stop_gradient(lags.poles / system.wake_scale[0]),
                frequency_scale,
                vmax,
                options,
            )
            return root, (flags, held)

    if options.differentiable:
        root, aux = jax.lax.custom_root(g, vmax, solve, _scalar_tangent_solve, has_aux=True)
    else:
        root, aux = solve(None, None)
    flags, held = jax.lax.stop_gradient(aux)
    found, converged, from_rest, finite, certified = flags > 0.5
    # NaN or inf in the input reads NON_FINITE (as under jit before any check);
    # INVALID_INPUT is for finite values out of range.
    input_finite = jnp.isfinite(vmax_given) & jnp.all(
        jnp.stack([jnp.all(jnp.isfinite(x)) for x in jax.tree_util.tree_leaves(model)])
    )
    status = status_code(
        finite & input_finite, found, converged, from_rest, certified, valid | ~input_finite
    )
    speed = jnp.where(found & finite, root, jnp.where(finite, jnp.inf, jnp.nan))
    speed = jnp.where(valid, speed, jnp.nan)
    return _Onset(speed, status, held, static_divergence, coefficients, frequency_scale)


def onset_speed(
    model: Model,
    lags: LagApproximation,
    vmax: ArrayLike = 5.0,
    options: SolverOptions = DEFAULT_OPTIONS,
) -> tuple[Float[Array, ""], Int[Array, ""]]:
    """Lowest instability onset speed in ``(0, vmax]`` and its :class:`Status` (one section).

    Differentiable in ``model`` and ``lags`` by implicit differentiation.
    Returns ``(speed, status)`` with ``speed = inf`` when there is no crossing.

    Raises:
        ValueError: for a concrete ``vmax`` that is not finite and positive, or
            a concrete model out of range.
    """
    _check_inputs(model, vmax)
    solve = _onset(model, lags, vmax, options)
    return solve.speed, solve.status


def normalise_mode(model: Model, vector: Complex[Array, " n"]) -> Complex[Array, " n"]:
    """Scale a mode so its reference dof (camber for a section) or else its largest
    component is ``1 + 0j``."""
    if model.reference_dof is not None:
        index = jnp.asarray(model.reference_dof)
    else:
        index = jnp.argmax(jnp.abs(vector))
    ref = vector[index]
    scaled = vector / jnp.where(ref == 0, 1.0, ref)
    # Exactly 1 + 0j (complex division leaves ~1e-17 in the phase).
    return jnp.where((jnp.arange(vector.shape[-1]) == index) & (ref != 0), 1.0 + 0j, scaled)


def critical_eigenvalue(
    model: Model, speed: ArrayLike, lags: LagApproximation
) -> tuple[Complex[Array, ""], Complex[Array, " n"]]:
    """Eigenvalue of largest real part (upper half-plane member of a pair) and its mode.

    The eigenvalue is differentiable; the mode (first ``n_dof`` state
    components, normalised by :func:`normalise_mode`) is computed without derivatives.
    """
    matrix = state_matrix(model, speed, lags)
    lam = dominant_eigenvalue(matrix)
    held_values, vectors = jnp.linalg.eig(jax.lax.stop_gradient(matrix))
    pick = jnp.argmin(jnp.abs(held_values - jax.lax.stop_gradient(lam)))
    mode = vectors[: model.n_dof, pick]
    return lam, normalise_mode(model, mode)


def _flutter_speed(
    model: Model,
    lags: LagApproximation,
    vmax: ArrayLike = 5.0,
    options: SolverOptions = DEFAULT_OPTIONS,
) -> FlutterResult:
    """Onset of flutter or divergence for one model: see :func:`flutter_speed`."""
    return flutter_speed_and_divergence(model, lags, vmax, options)[0]


def flutter_speed_and_divergence(
    model: Model,
    lags: LagApproximation,
    vmax: ArrayLike = 5.0,
    options: SolverOptions = DEFAULT_OPTIONS,
) -> tuple[FlutterResult, Float[Array, ""]]:
    """:func:`flutter_speed` (no input checks) and the lowest static divergence speed.

    The divergence speed (``inf`` if none, NaN for an invalid traced section)
    is the one the solve computes anyway, not differentiated; sweeps use it
    instead of a second :func:`~jaxflutter.solve.divergence.divergence_speed`.
    """
    speed, status, held, static_divergence, coefficients, frequency_scale = _onset(
        model, lags, vmax, options
    )
    found = jnp.isfinite(speed)
    safe_speed = jnp.where(found, speed, jnp.asarray(vmax, dtype=float))
    if held is None:
        lam = dominant_eigenvalue(coefficients.at(safe_speed))
        mode, slope = _mode_and_slope(model, jax.lax.stop_gradient(coefficients), safe_speed)
    else:
        # The refinement's last eigen-decomposition serves for the eigenvalue,
        # its derivative, the mode and the slope (no further eig).
        value, d_lambda, left, right = (
            held[2 * k] + 1j * held[2 * k + 1] for k in range(len(held) // 2)
        )
        if options.differentiable:
            lam = _held_eigenvalue(coefficients.at(safe_speed), value, left, right)
        else:
            lam = value
        mode = normalise_mode(model, right[: model.n_dof])
        slope = jnp.real(d_lambda)
    frequency = jnp.abs(jnp.imag(lam))
    # Relative to the structure's own lowest frequency (frequency_scale): a plunge
    # spring of 1e-8 omega_alpha has flutter frequencies far below any absolute tolerance.
    divergence = frequency <= options.frequency_tolerance * frequency_scale
    frequency = jnp.where(divergence, 0.0, frequency)
    nan = jnp.nan
    result = FlutterResult(
        speed=speed,
        frequency=jnp.where(found, frequency, nan),
        reduced_frequency=jnp.where(found, frequency / safe_speed, nan),
        kind=jnp.where(
            found, jnp.where(divergence, Kind.DIVERGENCE, Kind.FLUTTER), Kind.NONE
        ).astype(jnp.int32),
        eigenvector=jnp.where(found, mode, nan + 0j),
        status=status,
        growth_slope=jnp.where(found, slope, nan),
    )
    return result, static_divergence[0]


_flutter_speed_jit = jax.jit(_flutter_speed, static_argnames="options")


def flutter_speed(
    model: Model,
    lags: LagApproximation,
    vmax: ArrayLike = 5.0,
    options: SolverOptions = DEFAULT_OPTIONS,
) -> FlutterResult:
    """Onset of flutter or divergence by the state-space method, for one section.

    Args:
        model: one :class:`~jaxflutter.models.section.Section`, one
            :class:`~jaxflutter.system.AeroelasticSystem` or any model with
            ``to_system()`` (``jax.vmap`` for batches). Systems beyond
            :func:`certifiable` are solved by eig on the grid and get
            ``Status.NOT_CERTIFIED``.
        lags: wake model: ``JONES``, ``FIT`` or ``QUASI_STEADY``.
        vmax: upper end of the speed range, ``V / (b omega_alpha)``.
        options: grid and iteration counts.

    Raises:
        ValueError: for a concrete ``vmax`` that is not finite and positive, or a
            concrete section out of range (under ``jit``/``vmap`` an invalid
            lane gets ``Status.INVALID_INPUT`` and a NaN speed instead).

    Returns:
        :class:`FlutterResult`; ``speed`` is differentiable (``jit``, ``vmap``,
        ``grad``, ``jacfwd``, ``jacrev``), and so are ``frequency`` and
        ``reduced_frequency`` through the eigenvalue at the onset.
    """
    _check_inputs(model, vmax)
    return _flutter_speed_jit(model, lags, vmax, options)


class UnstableInterval(NamedTuple):
    """A speed interval in which the state-space system is unstable.

    Attributes:
        onset: speed where the largest growth rate rises through zero.
        recovery: speed where it falls back below zero; ``None`` if still unstable at ``vmax``.
        kind: ``"flutter"`` or ``"divergence"`` at the onset.
        frequency: ``omega / omega_alpha`` of the critical eigenvalue at the onset.
        dominant_dof: the dof with the largest modal amplitude at the onset.
    """

    onset: float
    recovery: float | None
    kind: str
    frequency: float
    dominant_dof: str


@functools.partial(jax.jit, static_argnames="rolled")
def _routh_bisect(
    chi: Array, lo: Array, hi: Array, lo_stable: Array, tol: float, rolled: bool
) -> Array:
    """Stability transitions in brackets ``[lo, hi]`` (any shape), by 60 Routh bisections."""

    def step(_, bracket):
        lo, hi = bracket
        mid = 0.5 * (lo + hi)
        same = routh_stable(chi, mid, tol, rolled) == lo_stable
        return jnp.where(same, mid, lo), jnp.where(same, hi, mid)

    lo, hi = jax.lax.fori_loop(0, 60, step, (lo, hi))
    return 0.5 * (lo + hi)


class IntervalArrays(NamedTuple):
    """Fixed-shape stability transitions of one model (the compiled part of
    :func:`unstable_intervals`); entry ``i`` is between the ``i``-th and next sample.

    Attributes:
        end: the transition speed, bisected to round-off (where ``change``).
        change: whether stability changes there.
        onset: whether it changes from stable to unstable (a recovery otherwise).
        frequency: ``|Im lambda|`` of the critical eigenvalue at each onset (0 elsewhere).
        dominant: index of the dof of largest modulus in the critical mode (onsets).
        frequency_scale: the system's :attr:`~jaxflutter.system.AeroelasticSystem.frequency_scale`.
    """

    end: Float[Array, " m"]
    change: Array
    onset: Array
    frequency: Float[Array, " m"]
    dominant: Int[Array, " m"]
    frequency_scale: Float[Array, ""]


def interval_arrays(
    model: Model,
    lags: LagApproximation,
    vmax: ArrayLike,
    n_grid: int = 400,
    growth_tolerance: float = DEFAULT_OPTIONS.growth_tolerance,
    rolled_routh: bool = False,
) -> IntervalArrays:
    """Every stability transition in ``(0, vmax]``, in fixed-shape arrays (jittable).

    The Routh test runs on the :func:`screening_grid`; every cell of the grid is
    searched for a hump narrower than a step and the hits kept in the cells
    the Hurwitz margin marks as dips (as the onset solve does for its lowest few);
    the samples in speed order give the transitions, each bisected to round-off.
    A system beyond :func:`certifiable` is screened by eig on the same grid
    instead (no hump search) and bisected on ``max Re lambda``.
    ``n_grid``, ``growth_tolerance`` and ``rolled_routh`` (as in :class:`SolverOptions`)
    are static.
    """
    tol = float(growth_tolerance)
    system = as_system(model)
    coefficients = _state_matrix_coefficients(system, lags)
    options = DEFAULT_OPTIONS._replace(n_grid=n_grid)
    grid = screening_grid(vmax, _system_divergence_speeds(system), options)
    if certifiable(system):
        poles = jnp.asarray(lags.poles) / system.wake_scale[0]
        chi = _characteristic_polynomial(coefficients, system.n_dof, poles)
        n_lag = poles.shape[0]
        stable, margin, slope = hurwitz_screen(chi, grid, tol, n_lag, True, rolled_routh)

        def search(cell):
            lo, hi, dip = cell
            hit = functools.partial(_search_dips, chi, lo, hi, tol, n_lag, 40, rolled_routh)
            return jax.lax.cond(dip, hit, lambda: jnp.asarray(jnp.inf))

        # Cell by cell, and only the cells that dip (few): the search is most of the work.
        hits = jax.lax.map(search, (grid[:-1], grid[1:], _dips(grid, stable, margin, slope)))

        def bisect(lo, hi, lo_stable):
            return _routh_bisect(chi, lo, hi, lo_stable, tol, rolled_routh)

    else:
        stable = jax.vmap(lambda u: _eig_stable(coefficients, u, tol))(grid)
        hits = jnp.full(grid.shape[0] - 1, jnp.inf)

        def bisect(lo, hi, lo_stable):
            return _eig_bisect(coefficients, lo[None], hi[None], lo_stable[None], tol)[0]

    # Samples in speed order with their stability; U = 0 counts as stable (the
    # structure alone is stable or neutral), so an onset below the grid is found.
    # A hit is unstable; cells without one (inf) sort to the end and are ignored.
    speeds = jnp.concatenate([jnp.zeros(1), grid, hits])
    states = jnp.concatenate([jnp.ones(1, bool), stable, jnp.zeros(hits.shape, bool)])
    order = jnp.argsort(speeds, stable=True)
    speeds, states = speeds[order], states[order]
    change = (states[:-1] != states[1:]) & jnp.isfinite(speeds[1:])
    hi = jnp.where(change, speeds[1:], speeds[:-1])

    def transition(slot):
        lo, hi, lo_stable, changes = slot
        return jax.lax.cond(
            changes, functools.partial(bisect, lo, hi, lo_stable), lambda: 0.5 * (lo + hi)
        )

    # Slot by slot, bisecting only where stability changes (a few of the many slots).
    ends = jax.lax.map(transition, (speeds[:-1], hi, states[:-1], change))
    onset = change & states[:-1]
    at = jnp.where(onset, ends, jnp.asarray(vmax, float))
    held = jax.lax.stop_gradient(coefficients)

    def critical(speed_and_onset):
        # One eig per onset only: the slots are many (every grid cell), onsets few.
        def eigen(speed):
            values, vectors = jnp.linalg.eig(held.at(speed))
            i = dominant_index(values)
            return jnp.abs(jnp.imag(values[i])), jnp.argmax(jnp.abs(vectors[: system.n_dof, i]))

        def none(speed):
            return jnp.zeros(()), jnp.zeros((), int)

        return jax.lax.cond(speed_and_onset[1], eigen, none, speed_and_onset[0])

    frequency, dominant = jax.lax.map(critical, (at, onset))
    return IntervalArrays(ends, change, onset, frequency, dominant, system.frequency_scale)


def _eig_stable(coefficients: StateMatrixCoefficients, speed: Array, tol: float) -> Array:
    return jnp.max(jnp.real(jnp.linalg.eigvals(coefficients.at(speed)))) <= tol


def _eig_bisect(
    coefficients: StateMatrixCoefficients, lo: Array, hi: Array, lo_stable: Array, tol: float
) -> Array:
    """Stability transitions in brackets ``[lo, hi]`` (1-D), by 60 eig bisections."""

    def step(_, bracket):
        lo, hi = bracket
        mid = 0.5 * (lo + hi)
        same = jax.vmap(lambda u: _eig_stable(coefficients, u, tol))(mid) == lo_stable
        return jnp.where(same, mid, lo), jnp.where(same, hi, mid)

    lo, hi = jax.lax.fori_loop(0, 60, step, (lo, hi))
    return 0.5 * (lo + hi)


_interval_arrays_jit = jax.jit(
    interval_arrays, static_argnames=("n_grid", "growth_tolerance", "rolled_routh")
)


def intervals_from_arrays(model: Model, arrays: IntervalArrays) -> list[UnstableInterval]:
    """The :class:`UnstableInterval` list of :func:`interval_arrays`' output (host side)."""
    end, change, onset = (np.asarray(x) for x in (arrays.end, arrays.change, arrays.onset))
    frequency, dominant = np.asarray(arrays.frequency), np.asarray(arrays.dominant)
    scale = float(arrays.frequency_scale)
    recoveries = list(end[change & ~onset])
    intervals = []
    for i in np.flatnonzero(change & onset):
        recovery = next((r for r in recoveries if r > end[i]), None)
        flutter = frequency[i] > DEFAULT_OPTIONS.frequency_tolerance * scale
        intervals.append(
            UnstableInterval(
                float(end[i]),
                None if recovery is None else float(recovery),
                "flutter" if flutter else "divergence",
                float(frequency[i]) if flutter else 0.0,
                model.dof_names[int(dominant[i])],
            )
        )
    return intervals


def unstable_intervals(
    model: Model,
    lags: LagApproximation,
    vmax: float = 5.0,
    *,
    n_grid: int = 400,
    growth_tolerance: float = DEFAULT_OPTIONS.growth_tolerance,
) -> list[UnstableInterval]:
    """Every unstable interval in ``(0, vmax]``, by the screening of :func:`flutter_speed`.

    The Routh test runs on the :func:`screening_grid` of ``n_grid`` uniform
    speeds (geometric below the first, both sides of every static divergence
    speed); every dip of the Hurwitz margin between stable grid speeds is
    followed down for a hump narrower than a grid step (as the onset solve
    does for its lowest few). Each end is then bisected on the Routh test to
    round-off, so both ends are exact to about ``1e-15`` relative. For reports
    and plots (concrete Python values, not differentiable); one compiled
    program per dof set and wake (:func:`interval_arrays`). Systems beyond
    :func:`certifiable` are screened by eig (no search for humps narrower than a step).
    """
    _check_inputs(model, vmax)
    # One model at a time, so compiling dominates: the rolled Routh array.
    arrays = _interval_arrays_jit(
        model,
        lags,
        vmax,
        n_grid=n_grid,
        growth_tolerance=float(growth_tolerance),
        rolled_routh=True,
    )
    return intervals_from_arrays(model, arrays)
