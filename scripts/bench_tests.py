"""Wall time and peak memory of a test tier, summed over every process it starts.

    python scripts/bench_tests.py [--warm] [--cache DIR] [PYTEST_ARGS ...]

Runs ``python -m pytest -p no:cacheprovider PYTEST_ARGS`` (default: the default tier, as
``pyproject.toml`` configures it) and samples, every 0.2 s, the resident memory of pytest
and all its descendants (xdist workers, command-line subprocesses) added together, so the
peak counts what the machine must hold at once. The tests' compilation cache starts empty
(a new folder, as in a fresh clone) unless ``--warm`` reuses ``--cache DIR`` from an earlier
run. Linux only (reads ``/proc``). Prints pytest's output, then the wall time, the peak
and pytest's summary line.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAGE = os.sysconf("SC_PAGE_SIZE")


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(c) for c in f.read().split()]
    except OSError:
        return []


def _memory(pid: int) -> tuple[int, int]:
    """(resident, proportional) bytes of one process: PSS shares each page among the
    processes that map it (JAX's shared libraries, once for all workers)."""
    with open(f"/proc/{pid}/statm") as f:
        rss = int(f.read().split()[1]) * PAGE
    try:
        with open(f"/proc/{pid}/smaps_rollup") as f:
            pss = next(int(line.split()[1]) * 1024 for line in f if line.startswith("Pss:"))
    except (OSError, StopIteration):
        pss = rss
    return rss, pss


def _tree_memory(root: int) -> tuple[int, int]:
    """(resident, proportional) bytes of ``root`` and every descendant still alive."""
    rss = pss = 0
    stack = [root]
    while stack:
        pid = stack.pop()
        try:
            one_rss, one_pss = _memory(pid)
        except OSError:
            continue
        rss, pss = rss + one_rss, pss + one_pss
        stack.extend(_children(pid))
    return rss, pss


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--warm", action="store_true", help="reuse --cache from a last run")
    parser.add_argument("--cache", type=Path, help="the tests' compilation cache folder")
    args, pytest_args = parser.parse_known_args()
    if args.warm and args.cache is None:
        parser.error("--warm needs --cache DIR")
    cache = args.cache or Path(tempfile.mkdtemp(prefix="jaxflutter-test-cache-"))
    env = dict(os.environ, JAXFLUTTER_TEST_CACHE=str(cache))
    command = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *pytest_args]
    with tempfile.TemporaryFile("w+") as log:
        start = time.perf_counter()
        process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
        peak_rss = peak_pss = 0
        while process.poll() is None:
            rss, pss = _tree_memory(process.pid)
            peak_rss, peak_pss = max(peak_rss, rss), max(peak_pss, pss)
            time.sleep(0.2)
        wall = time.perf_counter() - start
        log.seek(0)
        out = log.read()
    summary = [line for line in out.splitlines() if " passed" in line or " failed" in line]
    print(out.rstrip())
    print(f"command: {' '.join(command)}")
    print(f"cache: {cache} ({'warm' if args.warm else 'empty at start'})")
    print(f"wall: {wall:.1f} s ({wall / 60:.1f} min)")
    print(
        f"peak memory, all processes together: {peak_pss / 2**30:.2f} GiB proportional (PSS), "
        f"{peak_rss / 2**30:.2f} GiB resident (RSS, shared pages counted in each process)"
    )
    print(f"pytest: {summary[-1] if summary else out[-2000:]} (exit status {process.returncode})")
    return process.returncode


if __name__ == "__main__":
    raise SystemExit(main())
