"""Issue 3 benchmark: one flutter speed plus its full gradient, and vmap over 1,000 sections.

Both bracketing stages of ``flutter_speed`` run in the same process: the
default Routh-Hurwitz bracketing (``bracket="polynomial"``, one ``eig`` per
section) and the eig-grid reference (``bracket="eig"``). Prints medians after
compilation, the ratio, and how many of the 1,000 sections each converged.

Usage: python scripts/bench_flutter.py [--repeats N]
"""

from __future__ import annotations

import argparse

import jax
import numpy as np
from timing import median_seconds

import jaxflutter as jf


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    section = jf.thin_plate_section(0.0, 0.2, 1.0, 0.1)
    rng = np.random.default_rng(0)
    n = 1000
    batch = jf.thin_plate_section(
        0.0, rng.uniform(0.05, 0.5, n), rng.uniform(0.3, 2.0, n), rng.uniform(0.05, 2.0, n)
    ).broadcast()
    for name, lags in [("fit", jf.FIT8), ("jones", jf.JONES)]:
        per_section = {}
        for bracket in ("polynomial", "eig"):
            options = jf.SolverOptions(bracket=bracket)

            def speed(s, lags=lags, options=options):
                return jf.flutter_speed(s, lags, options=options).speed

            value_and_grad = jax.jit(jax.value_and_grad(speed))
            jax.block_until_ready(value_and_grad(section))  # compile
            single = median_seconds(lambda f=value_and_grad: f(section), 10 * args.repeats)
            batched = jax.jit(
                jax.vmap(
                    lambda s, lags=lags, options=options: jf.flutter_speed(s, lags, options=options)
                )
            )
            status = np.asarray(batched(batch).status)  # compile
            per_section[bracket] = median_seconds(lambda f=batched: f(batch), args.repeats) / n
            print(
                f"{name:5s} {bracket:10s}: speed + full gradient {single * 1e3:.2f} ms "
                f"(target <= 2 ms); vmap over {n} sections "
                f"{per_section[bracket] * 1e3:.3f} ms per section (target <= 0.2 ms); "
                f"converged {np.sum(status == jf.Status.CONVERGED)}, "
                f"no crossing {np.sum(status == jf.Status.NO_CROSSING)}, "
                f"other {np.sum(status > jf.Status.NO_CROSSING)}"
            )
        print(
            f"{name:5s} eig / polynomial per section: "
            f"{per_section['eig'] / per_section['polynomial']:.1f}x"
        )


if __name__ == "__main__":
    main()
