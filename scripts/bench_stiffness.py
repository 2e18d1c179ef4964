"""Benchmark: the converged Fig. 3 curve, camber stiffness of a cantilever plate vs aspect ratio.

Times, after compilation, :func:`jaxflutter.structure.camber_stiffness_curve` for
``nu = 0.3`` and aspect ratios ``s/2b = 1, 2, ..., 20`` on the default mesh
(16 chord elements, 48 spanwise; one compiled solve for every aspect ratio),
target <= 60 s, and the aspect-ratio convergence sweep behind the ``converged``
value. Prints medians of repeats and the converged value against ``16/3``.

    python scripts/bench_stiffness.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from timing import median_seconds

from jaxflutter.structure import plate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--nu", type=float, default=0.3)
    args = parser.parse_args()
    aspect = np.arange(1.0, 21.0)

    t0 = time.perf_counter()
    curve = plate.camber_stiffness_curve(aspect, args.nu)
    print(f"first call (compilation included): {time.perf_counter() - t0:.2f} s")

    t_curve = median_seconds(lambda: plate.camber_stiffness_curve(aspect, args.nu), args.repeats)
    print(
        f"Fig. 3 curve, {aspect.size} aspect ratios 1..20, nu = {args.nu:g}: "
        f"median {t_curve:.3f} s over {args.repeats} runs (target <= 60 s)"
    )

    conv_ar = plate.CONVERGENCE_ASPECT_RATIOS
    t_conv = median_seconds(lambda: plate.camber_stiffness_curve(conv_ar, args.nu), args.repeats)
    converged = plate.converged_camber_stiffness(args.nu)
    limits = plate.camber_stiffness_limits(args.nu)
    print(f"convergence sweep, aspect ratios {conv_ar}: median {t_conv:.3f} s")
    print(
        f"K_delta/(E eps^3): AR=1 {curve[0]:.6f}, AR=20 {curve[-1]:.8f}, "
        f"converged {converged:.8f}; limits 16/3 = {limits['free_anticlastic']:.8f}, "
        f"plane strain {limits['plane_strain']:.6f}"
    )


if __name__ == "__main__":
    main()
