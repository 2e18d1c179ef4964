"""Flutter-speed surfaces: vmapped onset solves over parameter grids, chunked and sharded.

:func:`sweep` solves the state-space onset (:func:`~jaxflutter.flutter.flutter_speed`)
at every point of the grid ``a x kappa x wz x wd``. Points go through in
fixed-size chunks, so memory is bounded whatever the grid size and the solve
compiles once; each chunk is laid across every JAX device present (a
``NamedSharding`` over a one-axis mesh of the batch), so the same call scales
over several GPUs or hosts without code changes. The solve is elementwise in
the batch, so the partitioned computation needs no communication.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple

import jax
import numpy as np
from jax.sharding import NamedSharding, PartitionSpec

from .flutter import DEFAULT_OPTIONS, SolverOptions, flutter_speed_and_divergence
from .lags import FIT8, LagApproximation
from .section import DOF_NAMES, Section, check_range, parse_dofs, thin_plate_section

AXES = ("a", "kappa", "wz", "wd")


class SweepResult(NamedTuple):
    """Onset over a grid; arrays are ``[ia, ik, iz, id]`` in ``AXES`` order.

    The ``a`` and ``kappa`` axes are dropped where they hold one value, so the
    Fig. 13 case (one ``a``, one ``kappa``) gives ``[iz, id]``; ``wz`` and
    ``wd`` are always kept (one ``wz`` gives ``[1, n_wd]``).

    Attributes:
        axes: the grid values per axis name (``a``, ``kappa``, ``wz``, ``wd``), 1-D.
        speed: onset speed ``V/(b omega_alpha)``, ``inf`` where none below ``vmax``.
        frequency: ``omega/omega_alpha`` at the onset (NaN where none).
        kind: 0 none, 1 flutter, 2 divergence.
        status: :class:`~jaxflutter.flutter.Status` codes.
        divergence_speed: static divergence speed (``inf`` where none).
    """

    axes: dict[str, np.ndarray]
    speed: np.ndarray
    frequency: np.ndarray
    kind: np.ndarray
    status: np.ndarray
    divergence_speed: np.ndarray

    def save(self, path: str) -> None:
        """Write an ``.npz`` with the axes and the result arrays."""
        np.savez(
            path,
            **self.axes,
            speed=self.speed,
            frequency=self.frequency,
            kind=self.kind,
            status=self.status,
            divergence_speed=self.divergence_speed,
        )


def _solve_chunk(sections: Section, lags: LagApproximation, vmax, options: SolverOptions):
    result, divergence = jax.vmap(lambda s: flutter_speed_and_divergence(s, lags, vmax, options))(
        sections
    )
    return result.speed, result.frequency, result.kind, result.status, divergence


_solve_chunk_jit = jax.jit(_solve_chunk, static_argnames="options")


def _progress_bar(done: int, total: int, start: float) -> None:
    """Progress on stderr: a redrawn bar on a terminal, a plain line per chunk in a log."""
    elapsed = time.perf_counter() - start
    # No rate before the first chunk has taken measurable time (it would read "0/s").
    rate = f", {done / elapsed:,.0f} points/s" if elapsed > 1e-3 and done else ""
    if not sys.stderr.isatty():
        print(f"sweep: {done}/{total} points ({100 * done / total:.0f}%){rate}", file=sys.stderr)
        return
    width = 30
    filled = int(width * done / total)
    print(
        f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} points{rate}",
        end="" if done < total else "\n",
        file=sys.stderr,
        flush=True,
    )


def sweep(
    dofs: str | Sequence[str] = DOF_NAMES,
    *,
    a: float | Sequence[float] = 0.0,
    kappa: float | Sequence[float] = 0.2,
    wz: float | Sequence[float] = 1.0,
    wd: float | Sequence[float] = 1.0,
    structural_damping: float = 0.0,
    lags: LagApproximation = FIT8,
    vmax: float = 5.0,
    options: SolverOptions = DEFAULT_OPTIONS,
    chunk_size: int = 2048,
    progress: bool | Callable[[int, int, float], None] = False,
) -> SweepResult:
    """Onset of flutter or divergence on the grid ``a x kappa x wz x wd`` (thin plate).

    Args:
        dofs: active dofs.
        a, kappa, wz, wd: a value or a 1-D sequence per axis (``wz = omega_zeta/omega_alpha``,
            ``wd = omega_delta/omega_alpha``).
        structural_damping: ``g_s`` on every dof.
        lags: wake model of the state space.
        vmax: upper end of the speed range.
        options: onset-solver settings.
        chunk_size: points per compiled call (rounded up to a multiple of the device count).
        progress: ``True`` for a progress bar on stderr, or a callback ``(done, total, t0)``.

    Returns:
        :class:`SweepResult`.
    """
    dofs = parse_dofs(dofs)
    values = {
        name: np.atleast_1d(np.asarray(v, dtype=float))
        for name, v in zip(AXES, (a, kappa, wz, wd), strict=True)
    }
    for name, v in values.items():
        if v.ndim != 1 or v.size == 0:
            raise ValueError(f"{name} must be a number or a non-empty 1-D sequence")
    check_range("vmax", vmax, 0.0)
    if not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    mesh_values = np.meshgrid(*values.values(), indexing="ij")
    shape = mesh_values[0].shape
    flat = [m.ravel() for m in mesh_values]
    total = flat[0].size
    # Every point validated once, on the host, with the user-facing messages.
    points = thin_plate_section(*flat, dofs=dofs, structural_damping=structural_damping).broadcast()
    points = jax.tree_util.tree_map(np.asarray, points)
    devices = jax.devices()
    if devices[0].platform == "cpu":
        # Host "devices" share one intra-op thread pool, so sharding gains no
        # compute; and two of them calling jaxlib's batched LAPACK kernels at
        # once deadlock in that pool (seen: XLA_FLAGS=...device_count=2 and a
        # chunk of 512 points hang for ever).
        devices = devices[:1]
    n_dev = len(devices)
    chunk = -(-min(chunk_size, total) // n_dev) * n_dev
    # Auto axis: XLA propagates the batch sharding through the elementwise solve
    # (explicit sharding-in-types would demand annotations on every gather).
    mesh = jax.make_mesh(
        (n_dev,), ("points",), axis_types=(jax.sharding.AxisType.Auto,), devices=devices
    )
    sharding = NamedSharding(mesh, PartitionSpec("points"))
    outputs: list[list[np.ndarray]] = [[] for _ in range(5)]
    report = _progress_bar if progress is True else (progress or None)
    start = time.perf_counter()
    for lo in range(0, total, chunk):
        n = min(chunk, total - lo)

        def take(field: np.ndarray, lo: int = lo, n: int = n) -> np.ndarray:
            # Pad the last chunk with copies of its first point: one compilation.
            part = field[lo : lo + n]
            return np.concatenate([part, np.full(chunk - n, part[0])])

        sections = jax.device_put(jax.tree_util.tree_map(take, points), sharding)
        result = _solve_chunk_jit(sections, lags, vmax, options)
        for store, array in zip(outputs, result, strict=True):
            store.append(np.asarray(array)[:n])
        if report:
            report(min(lo + chunk, total), total, start)
    keep = tuple(
        i for i, (name, v) in enumerate(values.items()) if v.size > 1 or name in ("wz", "wd")
    )
    squeezed = tuple(s for i, s in enumerate(shape) if i in keep)

    def arrange(store: list[np.ndarray]) -> np.ndarray:
        return np.concatenate(store).reshape(shape).reshape(squeezed)

    speed, frequency, kind, status, divergence = (arrange(s) for s in outputs)
    return SweepResult(values, speed, frequency, kind, status, divergence)
