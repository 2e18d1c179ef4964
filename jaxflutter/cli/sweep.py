"""``jaxflutter sweep``: onset-speed surface over a grid of frequency ratios (Fig. 13)."""

from __future__ import annotations

import argparse

import numpy as np

from ..flutter import Status
from ._common import (
    SECTION_OPTIONS,
    add_aero_option,
    check_output,
    finite_float,
    lags_from_name,
    name_option,
    positive_speed,
)

#: grid points at most: the host holds every point's section (about 150 bytes a point).
MAX_POINTS = 10**8
#: the options that set the parameters :func:`jaxflutter.sweep.sweep` names.
SWEEP_OPTIONS = {**SECTION_OPTIONS, "vmax": "--vmax", "chunk_size": "--chunk"}
#: statuses that are a result: converged, no crossing, unstable from rest.
OK_STATUS = (Status.CONVERGED, Status.NO_CROSSING, Status.UNSTABLE_FROM_REST)


def parse_axis(option: str, text: str) -> np.ndarray:
    """``start:stop:count`` (linear, ``1 <= count <= MAX_POINTS``) or a single number."""
    parts = text.split(":")
    try:
        if len(parts) == 1:
            return np.array([float(parts[0])])
        if len(parts) == 3:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if 1 <= count <= MAX_POINTS and np.isfinite(start) and np.isfinite(stop):
                return np.linspace(start, stop, count)
    except ValueError:
        pass
    raise ValueError(
        f"{option} must be a number or start:stop:count (1 <= count <= {MAX_POINTS:g}), "
        f"got {text!r}"
    )


def register(sub) -> None:
    p = sub.add_parser("sweep", help="onset-speed surface over (wd, wz) [, a, kappa] grids")
    p.add_argument("--dofs", default="plunge,pitch,camber", help="active dofs")
    p.add_argument("--a", default="0", help="elastic axis: value or start:stop:count")
    p.add_argument("--kappa", default="0.2", help="inverse mass ratio: value or start:stop:count")
    p.add_argument("--wz", default="1", help="omega_zeta/omega_alpha: value or start:stop:count")
    p.add_argument("--wd", default="1", help="omega_delta/omega_alpha: value or start:stop:count")
    p.add_argument("--gs", type=finite_float, default=0.0, help="structural damping g_s")
    add_aero_option(p, choices=("fit", "jones", "quasi-steady"))
    p.add_argument("--vmax", type=finite_float, default=5.0, help="upper speed, V/(b omega_alpha)")
    p.add_argument("--chunk", type=int, default=2048, help="points per compiled call")
    p.add_argument("--out", required=True, metavar="NPZ", help="write the results (.npz) here")
    p.add_argument("--plot", metavar="PNG", help="draw the (wd, wz) surface")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..sweep import sweep

    # Every option checked before the sweep, which may run for hours.
    axes = {
        name: parse_axis(f"--{name}", getattr(args, name)) for name in ("a", "kappa", "wz", "wd")
    }
    total = int(np.prod([v.size for v in axes.values()]))
    if total > MAX_POINTS:
        raise ValueError(
            f"--a, --kappa, --wz, --wd: {total:,} grid points, at most {MAX_POINTS:,} "
            "(split the sweep)"
        )
    vmax = positive_speed("--vmax", args.vmax)
    if args.chunk < 1:
        raise ValueError(f"--chunk must be a number of points >= 1, got {args.chunk}")
    check_output("--out", args.out, (".npz",))
    if args.plot:
        ranges = {name for name, v in axes.items() if v.size > 1}
        if ranges != {"wz", "wd"}:
            raise ValueError("--plot needs exactly --wz and --wd as ranges (a 2-D surface)")
        check_output("--plot", args.plot)
    try:
        result = sweep(
            args.dofs,
            **axes,
            structural_damping=args.gs,
            lags=lags_from_name(args.aero),
            vmax=vmax,
            chunk_size=args.chunk,
            progress=True,
        )
    except ValueError as err:  # the library names its parameters; the user typed options
        raise name_option(err, SWEEP_OPTIONS) from None
    result.save(args.out)
    kinds = np.bincount(result.kind.ravel(), minlength=3)
    print(
        f"{result.speed.size} points: {kinds[1]} flutter, {kinds[2]} divergence, "
        f"{kinds[0]} stable below V* = {vmax:g}; wrote {args.out}"
    )
    bad = int(np.count_nonzero(~np.isin(result.status, OK_STATUS)))
    if bad:
        print(f"warning: {bad} points have no reliable onset (their status is in the npz)")
    if args.plot:
        from ..plotting import plot_surface

        plot_surface(
            axes["wd"],
            axes["wz"],
            result.speed,
            result.kind,
            path=args.plot,
            title=f"{args.dofs}: a = {axes['a'][0]:g}, kappa = {axes['kappa'][0]:g} "
            f"({args.aero} wake)",
        )
        print(f"wrote {args.plot}")
    return 1 if bad else 0
