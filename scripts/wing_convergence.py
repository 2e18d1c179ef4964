"""Convergence of the Goland wing's flutter point with beam elements and kept modes.

Prints the V-g flutter speed (m/s) and frequency (rad/s) and the first two natural
frequencies (rad/s), for 2 .. 12 bending-torsion modes at 16 elements and for
2 .. 32 elements with every mode kept up to 8, beside the independent NumPy Galerkin
reference of tests/wing_reference.py (8 + 8 uncoupled modes) and Goland's published
strip-theory point (137.2 m/s, 70.7 rad/s).

Usage: python scripts/wing_convergence.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import jaxflutter as jf

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from wing_reference import GOLAND, UniformWing  # noqa: E402


def row(label: str, wing) -> None:
    r = jf.wing_flutter(wing)
    w = np.asarray(jf.wing_modes(wing).frequencies)
    print(
        f"| {label} | {float(r.speed):.4f} | {float(r.frequency):.4f} | {w[0]:.4f} | {w[1]:.4f} |"
    )


if __name__ == "__main__":
    ref = UniformWing(6.096, 0.9144, -0.34, 35.71, 0.2, 8.64, 9.77e6, 0.987e6, 1.225, 8, 8)
    speed, omega = ref.flutter()
    natural = ref.natural_frequencies()
    header = "| {} | V_F (m/s) | omega_F (rad/s) | omega_1 | omega_2 |\n|---|---|---|---|---|"
    print(header.format("modes (16 elements)"))
    for modes in (2, 3, 4, 6, 8, 12):
        row(str(modes), jf.wing(**GOLAND, n_elements=16, n_modes=modes))
    print()
    print(header.format("elements (8 modes)"))
    for elements in (2, 4, 8, 16, 32):
        row(str(elements), jf.wing(**GOLAND, n_elements=elements, n_modes=8))
    print()
    print(
        f"| NumPy Galerkin 8+8 | {speed:.4f} | {omega:.4f} | {natural[0]:.4f} | {natural[1]:.4f} |"
    )
    print("| Goland, published | 137.2 | 70.7 | 49.49 (uncoupled) | 87.09 (uncoupled) |")
