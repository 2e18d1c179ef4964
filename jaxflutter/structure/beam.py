"""Finite-element interpolation of a clamped-free beam with torsion and camber fields.

The span ``y = eta L`` (``eta`` in ``[0, 1]``) is cut into equal elements. The
bending deflection ``w`` is a cubic Hermite field (nodal ``w`` and ``dw/deta``),
so that the strain energy ``int EI w''^2`` is conforming; the twist ``theta``
and each camber amplitude ``delta_n`` are linear (hat) fields, conforming for
``int GJ theta'^2`` and a skin's ``int S delta_n'^2``. Every field is zero at
the clamped root node ``eta = 0``.

Nothing here depends on a property or a parameter: the tables are NumPy
arrays of the mesh, built once per mesh size, and every matrix of the wing is
a weighted sum over the Gauss points ``sum_g w_g f(eta_g) S_g^T S_g`` of them
(dense, so that JAX differentiates it without a scatter).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

__all__ = ["BeamTables", "beam_tables", "station_interpolation"]


class BeamTables(NamedTuple):
    """Field values at the Gauss points of a mesh, per unit nodal dof (static, NumPy).

    ``G = n_elements * n_gauss`` points, ``d = 1 + n_elements * (4 + n_camber)`` free
    dofs: the root's ``dtheta/deta``, then per node ``w, dw/deta, theta, dtheta/deta,
    delta_1 ...``.

    Attributes:
        eta: Gauss points ``y / L``, ``(G,)``.
        weights: Gauss weights in ``eta`` (they sum to 1), ``(G,)``.
        deflection: ``w``, ``(G, d)``.
        curvature: ``d^2 w / deta^2``, ``(G, d)``.
        twist: ``theta``, ``(G, d)``.
        twist_rate: ``d theta / deta``, ``(G, d)``.
        camber: ``delta_n``, ``(n_camber, G, d)``.
        camber_rate: ``d delta_n / deta``, ``(n_camber, G, d)``.
        beam_dofs: indices of the bending and torsion dofs, ``(1 + 4 n_elements,)``.
        camber_dofs: indices of the camber dofs, ``(n_camber n_elements,)``.
        node_eta: the free nodes ``y / L``, ``(n_elements,)``.
    """

    eta: np.ndarray
    weights: np.ndarray
    deflection: np.ndarray
    curvature: np.ndarray
    twist: np.ndarray
    twist_rate: np.ndarray
    camber: np.ndarray
    camber_rate: np.ndarray
    beam_dofs: np.ndarray
    camber_dofs: np.ndarray
    node_eta: np.ndarray


@functools.cache
def beam_tables(n_elements: int, n_camber: int = 0, n_gauss: int = 4) -> BeamTables:
    """Gauss-point tables of a uniform clamped-free mesh (see :class:`BeamTables`).

    ``n_gauss = 4`` integrates a cubic times a cubic times a linear property
    (the bending mass with a linearly varying mass per span) exactly.
    """
    if n_elements < 1:
        raise ValueError(f"n_elements must be >= 1, got {n_elements}")
    per_node = 4 + n_camber
    n_dof = 1 + n_elements * per_node
    h = 1.0 / n_elements
    xi, wx = np.polynomial.legendre.leggauss(n_gauss)
    xi = 0.5 * (xi + 1.0)  # on [0, 1]
    wx = 0.5 * wx
    n_points = n_elements * n_gauss
    eta = np.empty(n_points)
    weights = np.empty(n_points)
    deflection = np.zeros((n_points, n_dof))
    curvature = np.zeros((n_points, n_dof))
    twist = np.zeros((n_points, n_dof))
    twist_rate = np.zeros((n_points, n_dof))
    camber = np.zeros((n_camber, n_points, n_dof))
    camber_rate = np.zeros((n_camber, n_points, n_dof))

    def node_dof(node: int, offset: int) -> int | None:
        # The clamped root keeps only its twist rate (dof 0).
        if node == 0:
            return 0 if offset == 3 else None
        return 1 + (node - 1) * per_node + offset

    for e in range(n_elements):
        for j, (s, w) in enumerate(zip(xi, wx, strict=True)):
            g = e * n_gauss + j
            eta[g] = (e + s) * h
            weights[g] = w * h
            hermite = (1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3), 3 * s**2 - 2 * s**3,
                       h * (-(s**2) + s**3))  # fmt: skip
            hermite_dd = (
                (-6 + 12 * s) / h**2,
                (-4 + 6 * s) / h,
                (6 - 12 * s) / h**2,
                (-2 + 6 * s) / h,
            )
            linear = (1 - s, s)
            linear_d = (-1 / h, 1 / h)
            for node, base in ((e, 0), (e + 1, 2)):
                for k in range(2):
                    i = node_dof(node, k)
                    if i is not None:
                        deflection[g, i] = hermite[base + k]
                        curvature[g, i] = hermite_dd[base + k]
            hermite_d = (
                (-6 * s + 6 * s**2) / h,
                1 - 4 * s + 3 * s**2,
                (6 * s - 6 * s**2) / h,
                -2 * s + 3 * s**2,
            )
            for node, base in ((e, 0), (e + 1, 2)):
                for k in range(2):
                    i = node_dof(node, 2 + k)
                    if i is not None:
                        twist[g, i] = hermite[base + k]
                        twist_rate[g, i] = hermite_d[base + k]
            for local, node in enumerate((e, e + 1)):
                for n in range(n_camber):
                    i = node_dof(node, 4 + n)
                    if i is not None:
                        camber[n, g, i] = linear[local]
                        camber_rate[n, g, i] = linear_d[local]
    index = np.arange(1, n_dof).reshape(n_elements, per_node)
    return BeamTables(
        eta=eta,
        weights=weights,
        deflection=deflection,
        curvature=curvature,
        twist=twist,
        twist_rate=twist_rate,
        camber=camber,
        camber_rate=camber_rate,
        beam_dofs=np.concatenate([[0], index[:, :4].ravel()]),
        camber_dofs=index[:, 4:].ravel(),
        node_eta=h * np.arange(1, n_elements + 1),
    )


@functools.cache
def station_interpolation(n_stations: int, points: tuple[float, ...]) -> np.ndarray:
    """Linear interpolation from ``n_stations`` equally spaced stations on ``[0, 1]``.

    Returns ``P``, ``(len(points), n_stations)``: ``P @ values`` is the
    piecewise-linear field at ``points`` (a single station is a uniform field).
    """
    eta = np.asarray(points, dtype=float)
    if n_stations == 1:
        return np.ones((eta.size, 1))
    stations = np.linspace(0.0, 1.0, n_stations)
    return np.stack([np.interp(eta, stations, np.eye(n_stations)[i]) for i in range(n_stations)], 1)
