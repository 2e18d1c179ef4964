"""Flutter-constrained design loops: minimum mass and maximum flutter margin (optax, vmappable).

Both problems are solved by one augmented-Lagrangian loop over scaled,
box-bounded variables:

* the design variables ``x`` (any numeric :class:`~jaxflutter.models.design.Design`
  fields, e.g. ``thickness`` or its nodal values, ``camber_stiffness_factor``,
  ``elastic_axis``) are scaled to ``z = (x - lower) / (upper - lower)`` in
  ``[0, 1]`` and written ``z = sigmoid(u)``, so the inner solver (``optax.lbfgs``
  with its zoom line search) is unconstrained in ``u``;
* inequality constraints ``c_i(z) >= 0`` enter through the Powell-Hestenes-
  Rockafellar augmented Lagrangian ``L = f + sum_i psi(c_i, lambda_i, rho)``,
  ``psi = -lambda c + rho c^2 / 2`` while ``lambda - rho c > 0``, else
  ``-lambda^2 / (2 rho)``; after each inner solve ``lambda <- max(0, lambda - rho c)``
  and ``rho`` grows tenfold when the violation has not fallen fourfold;
* the loop stops on tolerances, not on an iteration count: KKT stationarity
  ``max |z - clip(z - grad_z L, 0, 1)| <= tolerance`` (the projected gradient of
  the Lagrangian with the updated multipliers, in scaled variables), violation
  ``max(0, -c) <= constraint_tolerance`` and complementarity
  ``lambda c <= constraint_tolerance``; ``max_iterations`` is only a cap;
* a requirement that no point within the bounds meets is reported as
  :attr:`OptStatus.INFEASIBLE`: the constraint is still violated at a point
  where, to first order, no move inside the bounds reduces the violation
  (typically a variable pinned at the bound that would help).

The loop is one ``jax.lax.while_loop`` with a fixed-shape state (the history is
preallocated to ``max_iterations``), so it ``jit``s and ``vmap``s over batches of
designs (:func:`minimum_mass_batch`); lanes that have converged stop changing
while the slowest lane finishes. Each iteration costs one flutter solve with its
gradient plus the line search's evaluations (usually one).

Constraint choice: the default ``"flutter"`` constraint is
``V_F / ((1 + margin) V_design) - 1 >= 0`` with the lowest onset speed of
:func:`jaxflutter.study.design_onset.design_flutter` (flutter or divergence), differentiable
by implicit differentiation; it is exact but only piecewise smooth. Use
``"ks"`` (:mod:`jaxflutter.study.constraints`, KS-aggregated damping ratios over the
speed range plus the divergence speed) when the lowest crossing switches
between modes along the path, when a hump mode may appear between grid
speeds, or when the flutter speed jumps (see ``opt/README.md``).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import optax
from jaxtyping import Array, ArrayLike, Float, Int

from jaxflutter.aero.lags import FIT8, LagApproximation
from jaxflutter.models.design import Design, design_properties
from jaxflutter.solve.flutter import DEFAULT_OPTIONS, SolverOptions, Status
from jaxflutter.study.constraints import design_ks_damping_constraint
from jaxflutter.study.design_onset import design_divergence_speed, design_flutter

#: Design fields that change the mass per span (not allowed in :func:`maximum_margin`).
MASS_FIELDS = ("thickness", "material_density", "semi_chord")


class OptStatus(enum.IntEnum):
    """Outcome of a design loop."""

    CONVERGED = 0  #: KKT conditions met to tolerance
    INFEASIBLE = 1  #: requirement not reachable within the bounds (violation locally minimal)
    MAX_ITERATIONS = 2  #: iteration or evaluation cap reached before the tolerances were met
    SOLVE_FAILED = 3  #: NaN, or the flutter solve did not converge at the final point
    STALLED = 4  #: no progress in two inner solves, KKT not met: a kink (mode switch); try "ks"


class SizingOptions(NamedTuple):
    """Static settings of the design loops (hashable).

    Attributes:
        tolerance: KKT stationarity in scaled variables ``z in [0, 1]``.
        constraint_tolerance: allowed violation of the normalised constraints.
        max_iterations: cap on the total number of inner (L-BFGS) iterations.
        max_evaluations: cap on flutter solves (trial points included); under
            ``vmap`` the slowest lane sets the cost of the whole batch.
        max_inner: cap on the iterations of one inner solve.
        penalty: initial augmented-Lagrangian penalty ``rho``.
        penalty_growth: factor on ``rho`` when the violation falls too slowly.
        max_penalty: upper limit of ``rho``.
        memory_size: L-BFGS memory.
        max_linesearch_steps: backtracking cap per iteration.
        initial_step: first cap on the step in scaled variables, ``max |dz|``.
        vmax_factor: flutter search range, ``vmax = vmax_factor * V_required``;
            no onset below it counts as ``V_F = vmax`` (constraint inactive). Not
            2: the optimum ``V_F = V_required`` would then sit on a node of the
            solver's bracketing grid, where the onset solve can fail to converge.
        solver: flutter-solve settings (grid, Newton steps).
        constraint: ``"flutter"`` (onset speed) or ``"ks"`` (KS damping + divergence).
        ks_rho: KS aggregation parameter (with ``"ks"``).
        ks_speeds: speeds in the KS grid (with ``"ks"``).
        ks_min_damping: required damping ratio ``zeta_min`` (with ``"ks"``).
        ks_scale: the KS value is divided by this before entering the loop.
    """

    tolerance: float = 1e-7
    constraint_tolerance: float = 1e-7
    max_iterations: int = 150
    max_evaluations: int = 300
    max_inner: int = 30
    penalty: float = 10.0
    penalty_growth: float = 10.0
    max_penalty: float = 1e10
    memory_size: int = 8
    max_linesearch_steps: int = 16
    initial_step: float = 0.1
    vmax_factor: float = 2.1
    solver: SolverOptions = DEFAULT_OPTIONS
    constraint: str = "flutter"
    ks_rho: float = 5000.0
    ks_speeds: int = 24
    ks_min_damping: float = 0.0
    ks_scale: float = 0.01


DEFAULT_SIZING = SizingOptions()


class History(NamedTuple):
    """Per-iteration record (rows past ``iterations`` are NaN / ``valid = False``).

    Attributes:
        variables: flat design variables, physical units, ``(max_iterations, n)``.
        objective: physical objective (mass per span kg/m, or flutter margin),
            ``(max_iterations,)``.
        flutter_speed: ``V_F`` in m/s (capped at ``vmax``; NaN with ``"ks"``),
            ``(max_iterations,)``.
        constraint: normalised constraints ``c`` (>= 0 feasible), ``(max_iterations, m)``.
        multipliers: Lagrange multipliers, ``(max_iterations, m)``.
        stationarity: projected-gradient norm of the (augmented) Lagrangian, ``(max_iterations,)``.
        outer: outer (multiplier) iteration index of the augmented Lagrangian; in
            SQP, 1 where the point follows a Hessian reset, else 0, ``(max_iterations,)``.
        evaluations: cumulative flutter solves when the row was accepted, ``(max_iterations,)``.
        valid: rows filled, ``(max_iterations,)``.
    """

    variables: Float[Array, "it n"]
    objective: Float[Array, " it"]
    flutter_speed: Float[Array, " it"]
    constraint: Float[Array, "it m"]
    multipliers: Float[Array, "it m"]
    stationarity: Float[Array, " it"]
    outer: Int[Array, " it"]
    evaluations: Int[Array, " it"]
    valid: Array


class SizingResult(NamedTuple):
    """Result of a design loop (batched leaves under ``vmap``).

    Attributes:
        variables: optimum of each design variable, ``{name: value}`` (field shapes, SI units).
        design: the optimum :class:`~jaxflutter.models.design.Design`.
        objective: physical objective at the optimum (mass per span in kg/m for
            :func:`minimum_mass`; flutter margin ``V_F / V_design - 1`` for
            :func:`maximum_margin`).
        mass_per_span: kg/m.
        flutter_speed: onset speed at the optimum, m/s (``inf`` if none below ``vmax``).
        flutter_status: :class:`~jaxflutter.solve.flutter.Status` of that solve.
        constraint: normalised constraint values ``(m,)``, >= 0 feasible;
            ``V_F / V_required - 1`` for the ``"flutter"`` constraint.
        multipliers: ``(m,)``.
        status: :class:`OptStatus` code.
        iterations: accepted points (history rows) used.
        evaluations: flutter solves with gradient (accepted and rejected trial points).
        outer_iterations: multiplier updates.
        stationarity: final KKT stationarity (scaled variables).
        violation: final ``max(0, -c)``.
        history: :class:`History`.
    """

    variables: dict[str, Array]
    design: Design
    objective: Float[Array, ""]
    mass_per_span: Float[Array, ""]
    flutter_speed: Float[Array, ""]
    flutter_status: Int[Array, ""]
    constraint: Float[Array, " m"]
    multipliers: Float[Array, " m"]
    status: Int[Array, ""]
    iterations: Int[Array, ""]
    evaluations: Int[Array, ""]
    outer_iterations: Int[Array, ""]
    stationarity: Float[Array, ""]
    violation: Float[Array, ""]
    history: History


# --- variables ----------------------------------------------------------------------------------

Bounds = Mapping[str, tuple[ArrayLike, ArrayLike]]


class _Packing(NamedTuple):
    names: tuple[str, ...]
    shapes: tuple[tuple[int, ...], ...]
    lower: Array
    upper: Array


def _packing(design: Design, variables: Bounds) -> _Packing:
    if not variables:
        raise ValueError("variables must name at least one Design field with (lower, upper)")
    names, shapes, lo, hi = [], [], [], []
    numeric = {
        name
        for name, field in design.__dataclass_fields__.items()
        if not field.metadata.get("static", False)
    }
    for name, (lower, upper) in variables.items():
        if name not in numeric:
            raise ValueError(
                f"variables: {name!r} is not a numeric Design field; allowed: "
                + ", ".join(sorted(numeric))
            )
        shape = jnp.shape(getattr(design, name))
        names.append(name)
        shapes.append(shape)
        lo.append(jnp.broadcast_to(jnp.asarray(lower, float), shape).ravel())
        hi.append(jnp.broadcast_to(jnp.asarray(upper, float), shape).ravel())
    return _Packing(tuple(names), tuple(shapes), jnp.concatenate(lo), jnp.concatenate(hi))


def _unpack(p: _Packing, x: Array) -> dict[str, Array]:
    out, i = {}, 0
    for name, shape in zip(p.names, p.shapes, strict=True):
        size = math.prod(shape)
        out[name] = x[i : i + size].reshape(shape)
        i += size
    return out


def _pack(p: _Packing, design: Design) -> Array:
    return jnp.concatenate([jnp.ravel(jnp.asarray(getattr(design, n), float)) for n in p.names])


def _check_bounds(p: _Packing) -> None:
    lo, hi = p.lower, p.upper
    if isinstance(lo, jax.core.Tracer) or isinstance(hi, jax.core.Tracer):
        return
    if not bool(jnp.all(jnp.isfinite(lo) & jnp.isfinite(hi) & (hi > lo))):
        raise ValueError("variables: every bound must be finite with lower < upper")


#: ``progress(accepted, iteration, outer, variables, objective, flutter_speed, constraints,
#: stationarity, evaluations)``: called (through ``jax.debug.callback``) after every
#: evaluation with NumPy values; rows with ``accepted`` false are rejected trial steps.
Progress = Callable[..., None]

# --- the augmented-Lagrangian loop ---------------------------------------------------------------


class _Point(NamedTuple):
    """An evaluated point: scaled variables, objective, constraints and their Jacobian."""

    z: Array
    f: Array
    c: Array
    jac: Array  # (1 + m, n) in z
    objective: Array
    speed: Array
    flutter_status: Array


class _State(NamedTuple):
    base: _Point  # last accepted point
    direction: Array  # search direction in z from base
    step: Array  # current trial step length
    value: Array  # L(base) with the current multipliers
    grad: Array  # grad_z L(base) with the current multipliers
    z_trial: Array
    backtracks: Array
    binding: Array  # bound-binding variables at base (bool, (n,))
    delta: Array  # cap on the trial step, max |dz|
    opt_state: Any
    lam: Array
    rho: Array
    prev_violation: Array
    z_inner: Array  # z when the current inner solve started
    stalls: Array  # consecutive inner solves without progress
    multiplier: Array  # KKT multiplier estimate max(0, lam - rho c) at base
    k: Array  # accepted points (history rows)
    evaluations: Array
    inner: Array
    outer: Array
    done: Array
    status: Array
    stationarity: Array
    violation: Array
    hist: History


def _evaluate_point(
    evaluate: Callable[[Array], tuple[Array, Array, Array, Array, Array]], z: Array, n_con: int
) -> _Point:
    """``evaluate`` at ``z`` with the Jacobian of ``(f, c)``: one forward or reverse pass."""
    n = z.shape[0]

    def values_and_aux(z):
        f, c, objective_phys, speed, flutter_status = evaluate(z)
        return jnp.concatenate([f[None], c]), (objective_phys, speed, flutter_status)

    if n < n_con + 1:
        # Fewer variables than outputs: forward mode, a batched JVP per variable
        # (also a smaller graph to compile than the reverse pass through eig).
        vals, push, (objective_phys, speed, flutter_status) = jax.linearize(
            values_and_aux, z, has_aux=True
        )
        jac = jax.vmap(push, out_axes=1)(jnp.eye(n, dtype=z.dtype))
    else:
        vals, vjp_fn, (objective_phys, speed, flutter_status) = jax.vjp(
            values_and_aux, z, has_aux=True
        )
        jac = jax.vmap(lambda e: vjp_fn(e)[0])(jnp.eye(n_con + 1, dtype=vals.dtype))
    return _Point(z, vals[0], vals[1:], jac, objective_phys, speed, flutter_status)


def _empty_history(max_iterations: int, n: int, n_con: int, outer_fill: int) -> History:
    """A :class:`History` of ``max_iterations`` unfilled rows."""
    nan_m = jnp.full((max_iterations, n_con), jnp.nan)
    nan_1 = jnp.full((max_iterations,), jnp.nan)
    return History(
        variables=jnp.full((max_iterations, n), jnp.nan),
        objective=nan_1,
        flutter_speed=nan_1,
        constraint=nan_m,
        multipliers=nan_m,
        stationarity=nan_1,
        outer=jnp.full((max_iterations,), outer_fill, jnp.int32),
        evaluations=jnp.zeros((max_iterations,), jnp.int32),
        valid=jnp.zeros((max_iterations,), bool),
    )


def _unevaluated_point(z0: Array, n_con: int) -> _Point:
    """Placeholder base point before the first evaluation (``f = inf``)."""
    return _Point(
        z=z0,
        f=jnp.asarray(jnp.inf),
        c=jnp.zeros((n_con,)),
        jac=jnp.zeros((n_con + 1, z0.shape[0])),
        objective=jnp.asarray(jnp.nan),
        speed=jnp.asarray(jnp.nan),
        flutter_status=jnp.asarray(0, jnp.int32),
    )


def _record(
    h: History,
    row: Array,
    flag: Array,
    variables: Array,
    base: _Point,
    multipliers: Array,
    stationarity: Array,
    outer: Array,
    evaluations: Array,
) -> History:
    """``h`` with row ``row`` filled from ``base`` where ``flag`` (an accepted point)."""

    def put(column: Array, value: Array) -> Array:
        return column.at[row].set(jnp.where(flag, value, column[row]))

    return History(
        variables=put(h.variables, variables),
        objective=put(h.objective, base.objective),
        flutter_speed=put(h.flutter_speed, base.speed),
        constraint=put(h.constraint, base.c),
        multipliers=put(h.multipliers, multipliers),
        stationarity=put(h.stationarity, stationarity),
        outer=put(h.outer, outer),
        evaluations=put(h.evaluations, evaluations),
        valid=put(h.valid, jnp.asarray(True)),
    )


def _backtracked_step(
    step: Array, slope: Array, value_trial: Array, value: Array, finite: Array
) -> Array:
    """Shorter step after a rejected trial: safeguarded quadratic interpolation of the
    line-search function (in ``[0.1, 0.5]`` of ``step``; a quarter without a model)."""
    denominator = 2.0 * (value_trial - value - slope * step)
    quadratic = -slope * step * step / jnp.where(denominator > 0, denominator, 1.0)
    return jnp.where(
        finite & (denominator > 0) & (slope < 0),
        jnp.clip(quadratic, 0.1 * step, 0.5 * step),
        0.25 * step,
    )


def _solve_failed(flutter_status: Array) -> Array:
    """A flutter solve that did not converge or gave non-finite numbers (its speed can be off)."""
    return (flutter_status == Status.NOT_CONVERGED) | (flutter_status == Status.NON_FINITE)


def _clip01(z: Array) -> Array:
    return jnp.clip(z, 0.0, 1.0)


def _psi(c: Array, lam: Array, rho: Array) -> Array:
    active = lam - rho * c > 0.0
    return jnp.sum(jnp.where(active, -lam * c + 0.5 * rho * c * c, -lam * lam / (2.0 * rho)))


def _grad_z(point: _Point, lam: Array, rho: Array) -> tuple[Array, Array]:
    """Gradient of the augmented Lagrangian in ``z`` and the multiplier estimate."""
    lam_hat = jnp.maximum(0.0, lam - rho * point.c)
    return point.jac[0] - lam_hat @ point.jac[1:], lam_hat


def _select(flag: Array, a: Any, b: Any) -> Any:
    return jax.tree.map(lambda x, y: jnp.where(flag, x, y), a, b)


def _projected_residual(z: Array, g: Array) -> Array:
    """``max |z - clip(z - g, 0, 1)|``: zero exactly at a bound-constrained stationary point."""
    return jnp.max(jnp.abs(z - _clip01(z - g)))


def _binding(z: Array, g: Array, eps: Array) -> Array:
    """Variables held at a bound: within ``eps`` of it with the gradient pushing outwards."""
    return ((z <= eps) & (g > 0.0)) | ((z >= 1.0 - eps) & (g < 0.0))


def _augmented_lagrangian_loop(
    evaluate: Callable[[Array], tuple[Array, Array, Array, Array, Array]],
    z0: Array,
    n_con: int,
    options: SizingOptions,
    to_physical: Callable[[Array], Array],
    progress: Progress | None = None,
) -> _State:
    """Minimise ``f(z)`` s.t. ``c(z) >= 0``, ``z in [0, 1]^n``, one evaluation per iteration.

    ``evaluate(z) -> (f, c, objective_phys, flutter_speed, flutter_status)``
    (``f`` scalar, ``c`` of shape ``(n_con,)``).

    Inner solver: projected L-BFGS with the two-metric (Bertsekas) active set:
    variables within ``eps`` of a bound with the gradient pushing outwards are
    moved by the projected gradient, the others by the ``optax.lbfgs``
    direction of the free gradient; trial points are projected onto the box
    (so bounds are met exactly) and accepted by an Armijo test on the projected
    step, or the step is shrunk by safeguarded quadratic interpolation. Each
    pass of the loop evaluates one trial point with its Jacobian; the inner
    and outer (multiplier) stopping tests are made at each accepted point. The
    graph holds a single copy of ``evaluate``, which keeps compilation short.
    """
    o = options
    n = z0.shape[0]
    opt = optax.lbfgs(memory_size=o.memory_size, linesearch=None)
    z0 = _clip01(z0)

    def point_at(z) -> _Point:
        return _evaluate_point(evaluate, z, n_con)

    i32 = jnp.int32
    state0 = _State(
        base=_unevaluated_point(z0, n_con),
        direction=jnp.zeros((n,)),
        step=jnp.asarray(1.0),
        value=jnp.asarray(jnp.inf),
        grad=jnp.zeros((n,)),
        z_trial=z0,  # the first pass evaluates z0 itself
        backtracks=jnp.asarray(0, i32),
        binding=jnp.zeros((n,), bool),
        delta=jnp.asarray(o.initial_step, float),
        opt_state=opt.init(z0),
        lam=jnp.zeros((n_con,)),
        rho=jnp.asarray(o.penalty, float),
        prev_violation=jnp.asarray(jnp.inf),
        z_inner=z0,
        stalls=jnp.asarray(0, jnp.int32),
        multiplier=jnp.zeros((n_con,)),
        k=jnp.asarray(0, i32),
        evaluations=jnp.asarray(0, i32),
        inner=jnp.asarray(0, i32),
        outer=jnp.asarray(0, i32),
        done=jnp.asarray(False),
        status=jnp.asarray(OptStatus.MAX_ITERATIONS, i32),
        stationarity=jnp.asarray(jnp.inf),
        violation=jnp.asarray(jnp.inf),
        hist=_empty_history(o.max_iterations, n, n_con, -1),
    )

    def body(s: _State) -> _State:
        trial = point_at(s.z_trial)
        value_trial = trial.f + _psi(trial.c, s.lam, s.rho)
        first = s.evaluations == 0
        # A trial whose flutter solve did not converge is treated like a failed
        # step (the line search backtracks to a nearby point): its speed can be off.
        unconverged = _solve_failed(trial.flutter_status)
        numbers = jnp.isfinite(value_trial) & jnp.all(jnp.isfinite(trial.jac))
        finite = numbers & ~unconverged
        predicted = jnp.dot(s.grad, trial.z - s.base.z)  # < 0 along a descent step
        # Armijo, with room for rounding once the predicted decrease is at noise level.
        noise = 1e-13 * (1.0 + jnp.abs(s.value))
        armijo = value_trial <= s.value + 1e-4 * predicted + noise
        accept = first | (finite & armijo)
        give_up = ~accept & (s.backtracks + 1 >= o.max_linesearch_steps)

        # Backtrack: safeguarded quadratic interpolation along the (projected) path.
        slope = jnp.dot(s.grad, s.direction)
        shrunk = _backtracked_step(s.step, slope, value_trial, s.value, finite)

        # The new base point (trial if accepted, else the old base when giving up).
        moved = accept | give_up
        base = _select(accept, trial, s.base)
        z = base.z
        # First point: least-squares multiplier estimate (non-negative), which makes
        # the first inner problem well conditioned when the constraint is active.
        jc = base.jac[1:]
        lam_ls = jnp.linalg.lstsq(jc.T, base.jac[0])[0]
        lam_in = jnp.where(
            first, jnp.maximum(0.0, jnp.where(jnp.isfinite(lam_ls), lam_ls, 0.0)), s.lam
        )
        grad_z, lam_hat = _grad_z(base, lam_in, s.rho)
        stationarity = _projected_residual(z, grad_z)
        violation = jnp.max(jnp.maximum(0.0, -base.c))
        inner_tol = jnp.maximum(o.tolerance, 1e-2 * 0.1 ** s.outer.astype(float))
        last_step = jnp.max(jnp.abs(trial.z - s.base.z))
        no_step = accept & ~first & (last_step <= 1e-3 * o.tolerance)
        inner_done = (stationarity <= inner_tol) | (s.inner + 1 >= o.max_inner) | give_up | no_step
        # A stall: an inner solve that ended without meeting its tolerance (line search
        # failures, no step, iteration cap) and without moving. (Near convergence the
        # inner solves legitimately move less than the tolerance.)
        moved_inner = jnp.max(jnp.abs(z - s.z_inner))
        stuck = inner_done & (stationarity > inner_tol) & (moved_inner <= o.tolerance)
        stalls = jnp.where(inner_done, jnp.where(stuck, s.stalls + 1, 0), s.stalls)

        complementarity = jnp.max(lam_hat * jnp.maximum(base.c, 0.0))
        kkt = (
            (stationarity <= o.tolerance)
            & (violation <= o.constraint_tolerance)
            & (complementarity <= o.constraint_tolerance)
        )
        weights = jnp.maximum(0.0, -base.c) / jnp.maximum(violation, 1e-300)
        grad_violation = -(weights @ base.jac[1:])
        infeasible = (
            (violation > o.constraint_tolerance)
            & (_projected_residual(z, grad_violation) <= o.tolerance)
            & (s.outer >= 1)
        )
        bad_solve = _solve_failed(base.flutter_status)
        failed = (first & ~numbers) | (kkt & bad_solve)
        stalled = inner_done & (stalls >= 2) & ~kkt
        stop = moved & (failed | (inner_done & (kkt | infeasible)) | stalled)
        status = jnp.where(
            failed,
            OptStatus.SOLVE_FAILED,
            jnp.where(
                kkt,
                OptStatus.CONVERGED,
                jnp.where(
                    infeasible | (violation > o.constraint_tolerance),
                    OptStatus.INFEASIBLE,
                    OptStatus.STALLED,
                ),
            ),
        ).astype(i32)
        outer_update = moved & inner_done & ~stop

        slow = violation > 0.25 * s.prev_violation
        rho_next = jnp.where(slow, jnp.minimum(s.rho * o.penalty_growth, o.max_penalty), s.rho)
        lam = jnp.where(outer_update, lam_hat, lam_in)
        rho = jnp.where(outer_update, rho_next, s.rho)

        # Two-metric projected L-BFGS direction from the base point.
        grad_new, _ = _grad_z(base, lam, rho)
        eps = jnp.minimum(1e-3, _projected_residual(z, grad_new))
        binding = _binding(z, grad_new, eps)
        # Fresh L-BFGS memory after a penalty change, a failed line search, a change
        # of the binding set, or a step without positive curvature (s . y <= 0).
        step_taken = z - s.base.z
        curvature = jnp.dot(step_taken, grad_new - s.grad)
        flat = (
            curvature
            <= 1e-12 * jnp.linalg.norm(step_taken) * jnp.linalg.norm(grad_new - s.grad) + 1e-300
        )
        reset = (
            (outer_update & (rho != s.rho))
            | give_up
            | jnp.any(binding != s.binding)
            | (moved & flat)
        )
        opt_state = _select(reset, opt.init(z), s.opt_state)
        free_grad = jnp.where(binding, 0.0, grad_new)
        lbfgs_direction, opt_state_new = opt.update(free_grad, opt_state, z)
        direction = jnp.where(binding, -grad_new, lbfgs_direction)
        # A non-descent free direction (should not happen): use steepest descent.
        descent = jnp.dot(free_grad, jnp.where(binding, 0.0, direction)) < 0
        direction = jnp.where(descent | jnp.all(binding), direction, -grad_new)
        value_base = base.f + _psi(base.c, lam, rho)
        # Step cap: about twice the last accepted step, halving at most per step (a
        # crude trust region that keeps L-BFGS's first steps, and steps across
        # linear stretches of the augmented Lagrangian, in range).
        delta = jnp.where(
            accept & ~first,
            jnp.clip(jnp.maximum(2.0 * last_step, 0.5 * s.delta), 1e-12, 1.0),
            jnp.where(give_up, jnp.maximum(0.1 * s.delta, 1e-12), s.delta),
        )
        free_size = jnp.max(jnp.where(binding, 0.0, jnp.abs(direction)))
        direction = jnp.where(
            binding, direction, direction * jnp.minimum(1.0, delta / jnp.maximum(free_size, 1e-300))
        )

        row = jnp.minimum(s.k, o.max_iterations - 1)
        hist = _record(s.hist, row, moved, to_physical(z), base, lam_in, stationarity, s.outer,
                       s.evaluations + 1)  # fmt: skip
        if progress is not None:
            jax.debug.callback(
                progress,
                moved,
                s.k,
                s.outer,
                to_physical(z),
                base.objective,
                base.speed,
                base.c,
                stationarity,
                s.evaluations + 1,
            )
        k = s.k + moved.astype(i32)
        evaluations = s.evaluations + 1
        cap = (k >= o.max_iterations) | (evaluations >= o.max_evaluations)
        step = jnp.where(moved, 1.0, shrunk)
        new_direction = jnp.where(moved, direction, s.direction)
        new_grad = jnp.where(moved, grad_new, s.grad)
        return _State(
            base=base,
            direction=new_direction,
            step=step,
            value=jnp.where(moved, value_base, s.value),
            grad=new_grad,
            z_trial=_clip01(base.z + step * new_direction),
            backtracks=jnp.where(moved, 0, s.backtracks + 1).astype(i32),
            binding=jnp.where(moved, binding, s.binding),
            delta=jnp.where(moved, delta, s.delta),
            opt_state=_select(moved, opt_state_new, s.opt_state),
            lam=lam,
            rho=rho,
            prev_violation=jnp.where(outer_update, violation, s.prev_violation),
            z_inner=jnp.where(outer_update, z, s.z_inner),
            stalls=jnp.where(moved, stalls, s.stalls).astype(i32),
            multiplier=jnp.where(moved, lam_hat, s.multiplier),
            k=k,
            evaluations=evaluations,
            inner=jnp.where(outer_update, 0, s.inner + moved.astype(i32)).astype(i32),
            outer=s.outer + outer_update.astype(i32),
            done=stop | cap,
            status=jnp.where(stop, status, OptStatus.MAX_ITERATIONS).astype(i32),
            stationarity=jnp.where(moved, stationarity, s.stationarity),
            violation=jnp.where(moved, violation, s.violation),
            hist=hist,
        )

    return jax.lax.while_loop(lambda s: ~s.done, body, state0)


# --- problems -------------------------------------------------------------------------------------


def _design_at(design: Design, packing: _Packing) -> Callable[[Array], Design]:
    def at(z: Array) -> Design:
        x = packing.lower + (packing.upper - packing.lower) * z
        return design.replace(**_unpack(packing, x))

    return at


def _initial_z(design: Design, packing: _Packing) -> Array:
    x0 = _pack(packing, design)
    return (x0 - packing.lower) / (packing.upper - packing.lower)


def _capped(speed: Array, vmax: Array) -> Array:
    return jnp.minimum(jnp.where(jnp.isfinite(speed), speed, vmax), vmax)


def _finish(
    state: _State,
    design_at: Callable[[Array], Design],
    packing: _Packing,
    n_con: int,
    flutter_at: Callable[[Design], Any] | None = None,
) -> SizingResult:
    """Result at the last accepted point (no re-evaluation, unless ``flutter_at`` is given)."""
    base = state.base
    z = base.z
    d = design_at(z)
    speed, flutter_status = base.speed, base.flutter_status
    if flutter_at is not None:
        r = flutter_at(d)
        speed, flutter_status = r.speed, r.status
    x = packing.lower + (packing.upper - packing.lower) * z
    return SizingResult(
        variables=_unpack(packing, x),
        design=d,
        objective=base.objective,
        mass_per_span=design_properties(d).mass_per_span,
        flutter_speed=speed,
        flutter_status=flutter_status,
        constraint=base.c[:n_con],
        multipliers=state.multiplier[:n_con],
        status=state.status,
        iterations=state.k,
        evaluations=state.evaluations,
        outer_iterations=state.outer,
        stationarity=state.stationarity,
        violation=state.violation,
        history=state.hist,
    )


def minimum_mass(
    design: Design,
    v_design: ArrayLike,
    margin: ArrayLike = 0.15,
    variables: Bounds | None = None,
    lags: LagApproximation = FIT8,
    options: SizingOptions = DEFAULT_SIZING,
    progress: Progress | None = None,
) -> SizingResult:
    """Minimum mass per span subject to ``V_F >= (1 + margin) V_design``, within bounds.

    Args:
        design: starting :class:`~jaxflutter.models.design.Design` (one design; see
            :func:`minimum_mass_batch` for batches). Its values of the variables
            are the starting point (clipped into the bounds).
        v_design: design speed ``V_design`` (m/s), scalar.
        margin: flutter margin; the requirement is ``V_required = (1 + margin) V_design``.
        variables: ``{field: (lower, upper)}`` of numeric design fields, bounds in
            SI units broadcast to the field's shape (e.g. nodal thickness). Default
            ``{"thickness": (0.25 t0, 4 t0)}`` around the design's thickness ``t0``.
        lags: wake model.
        options: :class:`SizingOptions` (``constraint="ks"`` for the KS damping constraint).
        progress: optional :data:`Progress` callback (e.g. a stderr display).

    Returns:
        :class:`SizingResult`: ``objective`` and ``mass_per_span`` in kg/m,
        ``constraint[0] = V_F / V_required - 1`` (capped at ``vmax_factor - 1``
        when no onset below ``vmax``), ``status`` an :class:`OptStatus` code.
        ``jit``- and ``vmap``-compatible (``variables`` keys and ``options`` static).
    """
    if variables is None:
        t0 = jnp.asarray(design.thickness, float)
        variables = {"thickness": (0.25 * t0, 4.0 * t0)}
    if options.constraint not in ("flutter", "ks"):
        raise ValueError(
            f"options.constraint must be 'flutter' or 'ks', got {options.constraint!r}"
        )
    packing = _packing(design, variables)
    _check_bounds(packing)
    design_at = _design_at(design, packing)
    v_design = jnp.asarray(v_design, float)
    v_required = (1.0 + jnp.asarray(margin, float)) * v_design
    vmax = options.vmax_factor * v_required
    m_ref = design_properties(design_at(jnp.ones_like(packing.lower))).mass_per_span
    o = options

    def flutter_at(d: Design):
        return design_flutter(d, lags, vmax, o.solver)

    def evaluate(z: Array):
        d = design_at(z)
        m = design_properties(d).mass_per_span
        if o.constraint == "flutter":
            r = flutter_at(d)
            c = jnp.stack([_capped(r.speed, vmax) / v_required - 1.0])
            return m / m_ref, c, m, r.speed, r.status
        h = design_ks_damping_constraint(
            d, lags, v_required, n_speeds=o.ks_speeds, rho=o.ks_rho, min_damping=o.ks_min_damping
        )
        vd = _capped(design_divergence_speed(d), vmax)
        c = jnp.stack([-h / o.ks_scale, vd / v_required - 1.0])
        return m / m_ref, c, m, jnp.asarray(jnp.nan), jnp.asarray(Status.CONVERGED, jnp.int32)

    n_con = 1 if o.constraint == "flutter" else 2
    state = _augmented_lagrangian_loop(
        evaluate,
        _initial_z(design, packing),
        n_con,
        o,
        lambda z: packing.lower + (packing.upper - packing.lower) * z,
        progress,
    )
    return _finish(state, design_at, packing, n_con, flutter_at if o.constraint == "ks" else None)


def maximum_margin(
    design: Design,
    v_design: ArrayLike,
    variables: Bounds | None = None,
    lags: LagApproximation = FIT8,
    options: SizingOptions = DEFAULT_SIZING,
    progress: Progress | None = None,
) -> SizingResult:
    """Maximise the flutter margin ``V_F / V_design - 1`` at fixed mass, within bounds.

    Args:
        design: starting design (its variable values are the starting point).
        v_design: design speed (m/s), scalar.
        variables: ``{field: (lower, upper)}``; default
            ``{"camber_stiffness_factor": (0.5, 4.0)}``. Add e.g.
            ``"elastic_axis": (-0.4, 0.2)``. Fields that change the mass
            (:data:`MASS_FIELDS`) are refused.
        lags: wake model.
        options: :class:`SizingOptions`; the search range is
            ``vmax = vmax_factor * V_design`` and a design with no onset below it
            scores ``V_F = vmax`` (margin ``vmax_factor - 1``, flat).
        progress: optional :data:`Progress` callback.

    Returns:
        :class:`SizingResult` with ``objective`` the margin ``V_F / V_design - 1``
        (``V_F`` capped at ``vmax``), no constraints. Stationarity is the projected
        gradient of ``-V_F / V_design`` in scaled variables; a maximum at a kink of
        ``V_F`` (two mechanisms with equal speeds, no vanishing gradient) ends as
        ``STALLED`` at the kink.
    """
    if variables is None:
        variables = {"camber_stiffness_factor": (0.5, 4.0)}
    bad = [n for n in variables if n in MASS_FIELDS]
    if bad:
        raise ValueError(
            f"maximum_margin keeps the mass fixed: {', '.join(bad)} cannot be a variable"
        )
    packing = _packing(design, variables)
    _check_bounds(packing)
    design_at = _design_at(design, packing)
    v_design = jnp.asarray(v_design, float)
    vmax = options.vmax_factor * v_design

    def flutter_at(d: Design):
        return design_flutter(d, lags, vmax, options.solver)

    def evaluate(z: Array):
        r = flutter_at(design_at(z))
        v = _capped(r.speed, vmax)
        return -v / v_design, jnp.ones((1,)), v / v_design - 1.0, r.speed, r.status

    state = _augmented_lagrangian_loop(
        evaluate,
        _initial_z(design, packing),
        1,
        options,
        lambda z: packing.lower + (packing.upper - packing.lower) * z,
        progress,
    )
    return _finish(state, design_at, packing, 0)


#: :func:`minimum_mass` compiled once per ``options`` / ``progress`` / variable names and
#: shapes (``jax.jit`` with those static); design, speeds, bounds and lags are traced, so
#: new values reuse the compiled loop. The ``optimize`` command uses it.
minimum_mass_jit = jax.jit(minimum_mass, static_argnames=("options", "progress"))

#: :func:`maximum_margin` compiled likewise.
maximum_margin_jit = jax.jit(maximum_margin, static_argnames=("options", "progress"))


# --- batches ----------------------------------------------------------------------------------


def batch_designs(design: Design, **fields: ArrayLike) -> Design:
    """A batch of designs: ``design`` with some scalar fields given as 1-D arrays.

    Every numeric leaf is broadcast to a leading batch axis of the common length
    (``thickness`` nodal values keep their trailing axis), ready for ``jax.vmap``.

    Args:
        design: the base design (one design).
        **fields: scalar design fields as arrays of shape ``(batch,)``.

    Returns:
        A :class:`~jaxflutter.models.design.Design` whose leaves have shape ``(batch, ...)``.
    """
    sizes = {int(jnp.shape(v)[0]) for v in fields.values() if jnp.ndim(v) == 1}
    if len(sizes) != 1 or any(jnp.ndim(v) != 1 for v in fields.values()):
        raise ValueError("batch_designs: give fields as 1-D arrays of one common length")
    n = sizes.pop()
    base = design.replace(**fields)

    def expand(name: str, value: Any) -> Array:
        if name in fields:
            return jnp.asarray(value, float)
        v = jnp.asarray(value, float)
        return jnp.broadcast_to(v, (n,) + v.shape)

    return base.replace(
        **{
            name: expand(name, getattr(base, name))
            for name, field in base.__dataclass_fields__.items()
            if not field.metadata.get("static", False)
        }
    )


def _batch_min_mass(designs, v_design, margin, variables, lags, options):
    v_axis = 0 if jnp.ndim(v_design) else None
    m_axis = 0 if jnp.ndim(margin) else None
    return jax.vmap(
        lambda d, v, m: minimum_mass(d, v, m, variables, lags, options),
        in_axes=(0, v_axis, m_axis),
    )(designs, v_design, margin)


_batch_min_mass_jit = jax.jit(_batch_min_mass, static_argnames=("options",))


def minimum_mass_batch(
    designs: Design,
    v_design: ArrayLike,
    margin: ArrayLike = 0.15,
    variables: Bounds | None = None,
    lags: LagApproximation = FIT8,
    options: SizingOptions = DEFAULT_SIZING,
) -> SizingResult:
    """:func:`minimum_mass` ``vmap``-ped over a batch of designs (one compiled loop).

    Args:
        designs: a batch (leaves with a leading batch axis, e.g. :func:`batch_designs`).
        v_design, margin: scalars, or ``(batch,)`` arrays.
        variables: as :func:`minimum_mass`, bounds shared by the batch; the default
            is ``(0.25 t0, 4 t0)`` around the first design's thickness.
        lags, options: as :func:`minimum_mass`.

    Returns:
        :class:`SizingResult` with a leading batch axis on every leaf; each lane
        equals the single-design solve (lanes stop changing once converged).
    """
    if variables is None:
        t0 = jnp.asarray(designs.thickness, float)[0]
        variables = {"thickness": (0.25 * t0, 4.0 * t0)}
    variables = {
        k: (jnp.asarray(lo, float), jnp.asarray(hi, float)) for k, (lo, hi) in variables.items()
    }
    return _batch_min_mass_jit(
        designs, jnp.asarray(v_design, float), jnp.asarray(margin, float), variables, lags, options
    )


__all__ = [
    "DEFAULT_SIZING",
    "MASS_FIELDS",
    "History",
    "OptStatus",
    "Progress",
    "SizingOptions",
    "SizingResult",
    "batch_designs",
    "maximum_margin",
    "minimum_mass",
    "maximum_margin_jit",
    "minimum_mass_batch",
    "minimum_mass_jit",
]
