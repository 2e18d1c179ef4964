"""Wing benchmarks (issue 13), after compilation, medians of repeated calls.

1. The Goland wing's flutter speed (V-g, exact C(k), 16 elements, 8 modes) plus its
   gradient with respect to 20 spanwise parameters (EI and GJ at 10 stations): one
   solve plus one adjoint pass (target <= 50 ms). Beside it, the independent
   NumPy/SciPy Galerkin V-g of tests/wing_reference.py (8 + 8 modes) for the same
   flutter speed, and the ratio, from the same run.
2. A 41-altitude matched-point envelope, 0 to 20 km (target <= 2 s).
3. The 10-station rib sizing of examples/goland_ribs.toml over 4 altitudes, compile
   included and excluded (target <= 60 s).

Usage: python scripts/bench_wing.py [repeats] [--no-sizing]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from timing import median_seconds

import jaxflutter as jf

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from wing_reference import GOLAND as GOLAND_WING  # noqa: E402
from wing_reference import UniformWing  # noqa: E402

GOLAND = {
    k: v
    for k, v in GOLAND_WING.items()
    if k
    in ("semi_span", "semi_chord", "elastic_axis", "mass_per_span", "cg_offset", "inertia_per_span")
}


def flutter_and_gradient(repeats: int) -> None:
    stations = np.ones(10)
    wing = jf.wing(**GOLAND, bending_stiffness=9.77e6 * stations,
                   torsion_stiffness=0.987e6 * stations)  # fmt: skip

    def speed(w):
        return jf.wing_flutter(w).speed

    solve = jax.jit(speed)
    both = jax.jit(jax.value_and_grad(speed))
    jax.block_until_ready(both(wing))
    jax.block_until_ready(solve(wing))
    t_solve = median_seconds(lambda: solve(wing), repeats)
    t_both = median_seconds(lambda: both(wing), repeats)
    value, gradient = both(wing)
    n_params = gradient.bending_stiffness.size + gradient.torsion_stiffness.size
    reference = UniformWing(6.096, 0.9144, -0.34, 35.71, 0.2, 8.64, 9.77e6, 0.987e6, 1.225, 8, 8)
    times = []
    for _ in range(max(3, repeats // 10)):
        start = time.perf_counter()
        ref_speed, _ = reference.flutter()
        times.append(time.perf_counter() - start)
    t_ref = float(np.median(times))
    print(f"Goland V_F = {float(value):.4f} m/s (NumPy reference {ref_speed:.4f} m/s)")
    print(f"  flutter solve:                        {t_solve * 1e3:8.2f} ms")
    print(
        f"  solve + gradient ({n_params} spanwise params): {t_both * 1e3:8.2f} ms  (target <= 50)"
    )
    print(f"  NumPy/SciPy reference solve:          {t_ref * 1e3:8.2f} ms  "
          f"(ratio reference / JAX solve {t_ref / t_solve:.1f}x)")  # fmt: skip


def envelope(repeats: int) -> None:
    wing = jf.wing(**GOLAND, bending_stiffness=9.77e6, torsion_stiffness=0.987e6)
    altitudes = jnp.linspace(0.0, 20000.0, 41)
    run = jax.jit(lambda w: jf.flutter_envelope(w, altitudes, vmax=600.0).tas)
    start = time.perf_counter()
    jax.block_until_ready(run(wing))
    first = time.perf_counter() - start
    t = median_seconds(lambda: run(wing), max(3, repeats // 10))
    print(
        f"41-altitude envelope: {t:.3f} s after compilation (target <= 2), first call {first:.1f} s"
    )


def sizing() -> None:
    from opt.sizing import OptStatus
    from opt.wing_sizing import minimum_rib_mass_jit

    wing = jf.read_wing_file(ROOT / "examples" / "goland_ribs.toml").wing
    altitudes = jnp.linspace(0.0, 12000.0, 4)
    args = (wing, altitudes, 100.0, (0.006, 0.096))
    start = time.perf_counter()
    result = jax.block_until_ready(minimum_rib_mass_jit(*args))
    first = time.perf_counter() - start
    start = time.perf_counter()
    jax.block_until_ready(minimum_rib_mass_jit(*args))
    second = time.perf_counter() - start
    status = OptStatus(int(result.status)).name
    print(f"10-station rib sizing (SQP): {first:.1f} s with compilation, {second:.1f} s without "
          f"(target <= 60); {status}, {int(result.iterations)} iterations, "
          f"{int(result.evaluations)} evaluations, KKT stationarity "
          f"{float(result.stationarity):.1e}, rib mass {float(result.rib_mass):.3f} kg, "
          f"min V-g margin {float(jnp.min(result.margins)):+.4f}")  # fmt: skip


if __name__ == "__main__":
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 and sys.argv[1].isdigit() else 30
    print(f"jax {jax.__version__}, backend {jax.default_backend()}")
    flutter_and_gradient(repeats)
    envelope(repeats)
    if "--no-sizing" not in sys.argv:
        sizing()
