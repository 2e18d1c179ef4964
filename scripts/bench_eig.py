"""Issue 2 benchmark: state matrix + eigenvalues for 10^5 (section, speed) pairs, vmapped.

Prints the median time per pair after compilation, for each wake model.
Usage: python scripts/bench_eig.py [n_pairs]
"""

from __future__ import annotations

import sys
import time

import jax
import numpy as np
from timing import median_seconds

import jaxflutter as jf


def main(n: int = 100_000, repeats: int = 5) -> None:
    rng = np.random.default_rng(0)
    sections = jf.thin_plate_section(
        rng.uniform(-0.5, 0.5, n),
        rng.uniform(0.05, 0.5, n),
        rng.uniform(0.2, 3.0, n),
        rng.uniform(0.05, 3.0, n),
    ).broadcast()
    speeds = rng.uniform(0.05, 3.0, n)
    print(
        f"{n} (section, speed) pairs, 3 dof, {jax.device_count()} {jax.default_backend()} device(s)"
    )
    for name, lags in [("jones", jf.JONES), ("fit", jf.FIT8)]:
        fun = jax.jit(jax.vmap(lambda s, u, lags=lags: jf.eigenvalues(s, u, lags)))
        t0 = time.perf_counter()
        jax.block_until_ready(fun(sections, speeds))
        compile_time = time.perf_counter() - t0
        median = median_seconds(lambda fun=fun: fun(sections, speeds), repeats)
        size = 6 + lags.n_lag
        print(
            f"  {name:5s} ({size}x{size}): median {median / n * 1e6:6.2f} us per pair "
            f"(first call incl. compilation {compile_time:.1f} s)"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
