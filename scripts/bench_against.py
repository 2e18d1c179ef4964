"""Run a benchmark script on this tree and on a baseline revision, in one run, and compare.

The baseline revision is checked out into a temporary ``git worktree`` and
imported through ``PYTHONPATH``; the two trees run alternately (baseline,
current, baseline, current, ...) so that machine noise falls on both. Every
output line of the benchmark whose words match between the two trees is
printed once with each number as ``baseline -> current (ratio current /
baseline)``, the median over the rounds.

Usage: python scripts/bench_against.py [--rounds N] REVISION SCRIPT [SCRIPT_ARGS...]
e.g.   python scripts/bench_against.py --rounds 3 e1a299c scripts/bench_sweep.py 200 500
(``--rounds`` goes before REVISION: after SCRIPT every word is the script's.)
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
ROOT = Path(__file__).resolve().parent.parent


def run(tree: Path, script: Path, args: list[str]) -> list[str]:
    """Output lines of ``script`` run with ``tree`` first on ``PYTHONPATH``."""
    env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{tree / 'scripts'}")
    out = subprocess.run(
        [sys.executable, str(script), *args],
        env=env,
        cwd=tree,
        check=True,
        capture_output=True,
        text=True,
    )
    return [line for line in out.stdout.splitlines() if line.strip()]


def numbers(line: str) -> tuple[str, list[float]]:
    """``(template, values)``: the line with its numbers replaced by ``#``, and the numbers."""
    return _NUMBER.sub("#", line), [float(x) for x in _NUMBER.findall(line)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", help="baseline git revision, e.g. e1a299c")
    parser.add_argument("script", help="benchmark script, relative to the repository root")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each tree (median)")
    parser.add_argument("script_args", nargs="*")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        baseline = Path(tmp) / "baseline"
        subprocess.run(
            [
                "git",
                "-C",
                str(ROOT),
                "worktree",
                "add",
                "-q",
                "--detach",
                str(baseline),
                args.revision,
            ],
            check=True,
        )
        try:
            outputs: dict[str, list[list[str]]] = {"baseline": [], "current": []}
            for _ in range(args.rounds):
                for name, tree in (("baseline", baseline), ("current", ROOT)):
                    outputs[name].append(run(tree, tree / args.script, args.script_args))
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(baseline)], check=True
            )
    print(f"{args.script} {' '.join(args.script_args)}: baseline {args.revision} -> current tree,")
    print(f"median of {args.rounds} alternating runs each; (x) = current / baseline")
    for index, (base_line, current_line) in enumerate(
        zip(outputs["baseline"][0], outputs["current"][0], strict=False)
    ):
        template = numbers(base_line)[0]
        if numbers(current_line)[0] != template:
            print(f"  baseline: {base_line}\n  current:  {current_line}")
            continue
        medians = {
            name: [
                statistics.median(column)
                for column in zip(
                    *(numbers(lines[index])[1] for lines in outputs[name]), strict=True
                )
            ]
            for name in outputs
        }
        print("  " + _fill(template, zip(medians["baseline"], medians["current"], strict=True)))


def _fill(template: str, pairs) -> str:
    """``template`` with each ``#`` replaced by ``baseline -> current (ratio)``."""
    parts = []
    for base, current in pairs:
        if base == current:
            parts.append(f"{base:.4g}")
        elif base:
            parts.append(f"{base:.4g} -> {current:.4g} ({current / base:.2f}x)")
        else:
            parts.append(f"{base:.4g} -> {current:.4g}")
    pieces = template.split("#")
    return "".join(p + q for p, q in zip(pieces, [*parts, ""], strict=True))


if __name__ == "__main__":
    main()
