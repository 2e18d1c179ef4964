"""Issue 14 benchmark: a command's whole-process time against a bare ``import jax``.

Runs, alternately and ``--repeats`` times each (median reported):

- ``python -c "import jax"``, the floor any JAX program pays;
- ``jaxflutter flutter --kappa 0.2 --wz 1 --wd 0.1 --json`` on a cold compilation
  cache (a new, empty ``JAXFLUTTER_CACHE_DIR`` for every run);
- the same on a warm cache (one folder, filled by an untimed first run).

Prints the medians, the two ratios to the bare import and the peak memory of the
command. Targets (issue 14): warm <= 2x, cold <= 4x.

Usage: python scripts/bench_startup.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMAND = ["flutter", "--kappa", "0.2", "--wz", "1", "--wd", "0.1", "--json"]


def timed(args: list[str], cache: str) -> float:
    """Wall seconds of one process run with ``JAXFLUTTER_CACHE_DIR=cache``."""
    env = dict(os.environ, JAXFLUTTER_CACHE_DIR=cache)
    start = time.perf_counter()
    subprocess.run(args, check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    repeats = parser.parse_args().repeats
    command = [sys.executable, "-m", "jaxflutter", *COMMAND]
    bare = [sys.executable, "-c", "import jax"]
    with tempfile.TemporaryDirectory() as folder:
        warm_cache = str(Path(folder) / "warm")
        timed(command, warm_cache)  # fills the warm cache
        times: dict[str, list[float]] = {"import": [], "cold": [], "warm": []}
        for i in range(repeats):
            times["import"].append(timed(bare, "off"))
            times["cold"].append(timed(command, str(Path(folder) / f"cold{i}")))
            times["warm"].append(timed(command, warm_cache))
    median = {name: statistics.median(values) for name, values in times.items()}
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(f"whole process, median of {repeats} alternating runs:")
    print(f"  python -c 'import jax': {median['import']:.2f} s")
    print(f"  jaxflutter {' '.join(COMMAND)}, cold cache: {median['cold']:.2f} s", end="")
    print(f" ({median['cold'] / median['import']:.1f}x import; target 4x)")
    print(f"  jaxflutter {' '.join(COMMAND)}, warm cache: {median['warm']:.2f} s", end="")
    print(f" ({median['warm'] / median['import']:.1f}x import; target 2x)")
    print(f"  peak memory of the command: {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
