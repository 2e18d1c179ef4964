"""A straight cantilever wing with compliant ribs, by strip theory on a beam.

The wing (semi-span ``L``, clamped at the root ``y = 0``) is a beam along its
elastic axis. Each spanwise strip is the typical section of
:mod:`~jaxflutter.models.camber_section`: at span station ``y`` the chordwise
deflection (positive down, metres) is

    z(x, y, t) = b [zeta + (x - a) theta + sum_n psi_n(x) delta_n],
    x in [-1, 1] (semi-chords), b = b(y), a = a(y),

and the beam deflection at the elastic axis is ``w = b (zeta + sum_n
psi_n(a) delta_n)``, so that, as in the section, the bending "spring" acts on
the deflection at the elastic axis. The fields are ``w(y)`` (bending, cubic
Hermite elements), ``theta(y)`` (twist, cubic Hermite too) and ``delta_n(y)`` (camber
of the ribs, linear), all zero at the root (:mod:`jaxflutter.structure.beam`).

Energies per unit span: kinetic, the section's mass matrix times ``m b^2``
(mass per span ``m``, static unbalance ``x_alpha`` in semi-chords aft of the
elastic axis, pitch inertia ``I_alpha`` about it, and the thin uniform plate's
camber inertia ``r_n^2 m b^2``); strain, ``EI w''^2 + GJ theta'^2 +
delta^T K_delta delta + S sum_n delta_n'^2`` (halved), with the ribs' camber
stiffness per span ``K_delta`` from a camber frequency (``m b^2 r_n^2
omega_n^2``) or from the rib plates of :func:`~jaxflutter.structure.rib_camber_stiffness`
(``b^2 K_plate width / pitch``), and ``S`` an optional spanwise coupling of the
camber through the skin.

Aerodynamics: strip theory. Each Gauss point of the span integral is a wake
channel carrying the section's closed-form thin-airfoil loads
(:mod:`jaxflutter.aero.thin_airfoil`) at its own semi-chord, per unit span
``pi rho b^4`` times the non-dimensional operators (``b^3 V`` for the rate
terms, ``b^2 V^2`` for the displacement terms), the wake at the local reduced
frequency ``omega b / V``. Two corrections scale each strip's circulatory
load: a lift-slope factor (any spanwise distribution, e.g. a lifting-line
``A / (A + 2)`` or a tip-loss shape) and Prandtl-Glauert ``1 / sqrt(1 - M^2)``.

The system's units: time ``omega_r t`` and speed ``U = V / (b_r omega_r)``,
with ``b_r`` the root semi-chord and ``omega_r`` the root's uncoupled torsion
frequency ``(pi / 2L) sqrt(GJ / I_alpha)`` (held constants: the physical
answers do not depend on them; :meth:`Wing.speed_unit` and
:meth:`Wing.frequency_unit` convert). The beam part is reduced to its lowest
in-vacuo bending-torsion modes (mass-normalised); the camber stays nodal.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float

from .._checks import check_range
from .._polynomial import polyval
from .._pytree import register_unchecked_pytree
from ..structure.beam import BeamTables, beam_tables, station_interpolation
from ..structure.ribs import rib_camber_stiffness
from ..system import AeroelasticSystem, merge_wake_channels
from .camber_section import (
    legendre_camber_shapes,
    modal_chebyshev_rows,
    modal_degree,
    plate_camber_inertia,
)
from .matrices import (
    equivalent_viscous_damping,
    modal_aero,
    modal_hysteretic_damping,
    modal_mass,
)

__all__ = ["Wing", "wing", "generalized_modes", "mode_fields", "STATION_FIELDS"]

#: Spanwise fields given at equally spaced stations from root to tip (a scalar is uniform).
STATION_FIELDS = (
    "semi_chord",
    "elastic_axis",
    "mass_per_span",
    "cg_offset",
    "inertia_per_span",
    "bending_stiffness",
    "torsion_stiffness",
    "camber_frequency",
    "rib_thickness",
    "skin_stiffness",
    "lift_slope_factor",
)


@dataclasses.dataclass(frozen=True)
class Wing:
    """A cantilever wing (SI units; build it with :func:`wing`, which checks the input).

    Spanwise fields (:data:`STATION_FIELDS`) hold values at equally spaced
    stations from root (first) to tip (last), linear in between; each may
    have its own number of stations (one: uniform).

    Attributes:
        semi_span: ``L`` (m).
        semi_chord: ``b(y)`` (m).
        elastic_axis: ``a(y)``, semi-chords aft of mid-chord.
        mass_per_span: ``m(y)`` (kg/m).
        cg_offset: ``x_alpha(y)``, semi-chords aft of the elastic axis.
        inertia_per_span: ``I_alpha(y)`` about the elastic axis (kg m).
        bending_stiffness: ``EI(y)`` (N m^2).
        torsion_stiffness: ``GJ(y)`` (N m^2).
        camber_frequency: ``omega_n(y)`` (rad/s), ``(stations, N)``: each camber
            mode's own frequency (``camber_source == "frequency"``).
        rib_thickness: the rib plate's thickness ``t(y)`` (m) (``camber_source == "ribs"``).
        rib_modulus, rib_poisson, rib_density: the rib plate's ``E`` (Pa), ``nu``, density (kg/m^3).
        rib_width_fraction: rib plate width over rib pitch, in ``(0, 1]``
            (1: a continuous compliant plate).
        camber_radii: ``r_n^2``, camber inertia over ``m b^2``, ``(N,)``.
        skin_stiffness: ``S(y)`` (N m): spanwise coupling of the camber (0: none).
        structural_damping: hysteretic ``g`` of every mode, in ``[0, 1)``.
        air_density: ``rho`` (kg/m^3).
        mach: free-stream Mach number for Prandtl-Glauert, in ``[0, 0.95]`` (0: off).
        lift_slope_factor: circulatory lift over 2-D thin-airfoil theory's, ``(stations,)``.
        n_elements: beam finite elements (static).
        n_modes: in-vacuo bending-torsion modes kept (static; ``None``: all).
        camber_shapes: the ribs' camber modes, power-basis coefficients (static; empty: none).
        camber_source: ``"frequency"`` or ``"ribs"`` (static).
        uniform_chord: ``b`` is the same at every station (static; then the strips
            share one wake and their lag states are merged).
    """

    semi_span: Float[Array, ""]
    semi_chord: Float[Array, " s"]
    elastic_axis: Float[Array, " s"]
    mass_per_span: Float[Array, " s"]
    cg_offset: Float[Array, " s"]
    inertia_per_span: Float[Array, " s"]
    bending_stiffness: Float[Array, " s"]
    torsion_stiffness: Float[Array, " s"]
    camber_frequency: Float[Array, "s N"]
    rib_thickness: Float[Array, " s"]
    rib_modulus: Float[Array, ""]
    rib_poisson: Float[Array, ""]
    rib_density: Float[Array, ""]
    rib_width_fraction: Float[Array, ""]
    camber_radii: Float[Array, " N"]
    skin_stiffness: Float[Array, " s"]
    structural_damping: Float[Array, ""]
    air_density: Float[Array, ""]
    mach: Float[Array, ""]
    lift_slope_factor: Float[Array, " s"]
    n_elements: int = dataclasses.field(default=16, metadata=dict(static=True))
    n_modes: int | None = dataclasses.field(default=None, metadata=dict(static=True))
    camber_shapes: tuple[tuple[float, ...], ...] = dataclasses.field(
        default=(), metadata=dict(static=True)
    )
    camber_source: str = dataclasses.field(default="frequency", metadata=dict(static=True))
    uniform_chord: bool = dataclasses.field(default=False, metadata=dict(static=True))

    # -- sizes and names -------------------------------------------------------------
    @property
    def n_camber(self) -> int:
        """Camber modes per rib ``N`` (0: rigid ribs)."""
        return len(self.camber_shapes)

    @property
    def n_beam_modes(self) -> int:
        """In-vacuo bending-torsion modes kept."""
        full = 1 + 4 * self.n_elements
        return full if self.n_modes is None else min(self.n_modes, full)

    @property
    def n_dof(self) -> int:
        """Coordinates of the system: beam modes, then camber at every node."""
        return self.n_beam_modes + self.n_camber * self.n_elements

    @property
    def dof_names(self) -> tuple[str, ...]:
        """``mode1 ...`` (beam modes), then ``camber@3`` (first camber mode, node 3), ..."""
        beam = tuple(f"mode{i + 1}" for i in range(self.n_beam_modes))
        names = ["camber"] + [f"camber{n + 2}" for n in range(1, self.n_camber)]
        camber = tuple(
            f"{names[n]}@{node + 1}"
            for node in range(self.n_elements)
            for n in range(self.n_camber)
        )
        return beam + camber

    @property
    def reference_dof(self) -> int | None:
        """Modes are normalised on their largest component."""
        return None

    def replace(self, **changes: Any) -> Wing:
        """A copy with fields changed (not re-checked: call :meth:`validate`)."""
        return dataclasses.replace(self, **changes)

    # -- units -----------------------------------------------------------------------
    def frequency_unit(self) -> Float[Array, ""]:
        """``omega_r`` (rad/s): the system's time unit is ``1 / omega_r``."""
        gj = jnp.asarray(self.torsion_stiffness)[..., 0]
        inertia = jnp.asarray(self.inertia_per_span)[..., 0]
        return jax.lax.stop_gradient(
            0.5 * math.pi / jnp.asarray(self.semi_span) * jnp.sqrt(gj / inertia)
        )

    def speed_unit(self) -> Float[Array, ""]:
        """``b_r omega_r`` (m/s): the system's speed ``U`` times this is ``V``."""
        return jax.lax.stop_gradient(jnp.asarray(self.semi_chord)[..., 0]) * self.frequency_unit()

    # -- checks ----------------------------------------------------------------------
    def _ranges(self, xp) -> list[tuple[str, Any, Any]]:
        """``(message, ok, value)`` for every range (``xp``: numpy, or jnp when traced)."""
        f = self._fields_at_stations(xp)
        checks = [
            ("semi_span: must be > 0 (m)", f["semi_span"] > 0, f["semi_span"]),
            ("semi_chord: must be > 0 (m)", f["semi_chord"] > 0, f["semi_chord"]),
            (
                "elastic_axis: must be in (-1, 1) semi-chords",
                xp.abs(f["elastic_axis"]) < 1,
                f["elastic_axis"],
            ),
            ("mass_per_span: must be > 0 (kg/m)", f["mass_per_span"] > 0, f["mass_per_span"]),
            (
                "cg_offset: must be in (-1, 1) semi-chords",
                xp.abs(f["cg_offset"]) < 1,
                f["cg_offset"],
            ),
            (
                "inertia_per_span: must be > mass_per_span (b cg_offset)^2 (kg m), "
                "for a positive-definite section mass",
                f["inertia_per_span"]
                > f["mass_per_span"] * (f["semi_chord"] * f["cg_offset"]) ** 2,
                f["inertia_per_span"],
            ),
            (
                "bending_stiffness: must be > 0 (N m^2)",
                f["bending_stiffness"] > 0,
                f["bending_stiffness"],
            ),
            (
                "torsion_stiffness: must be > 0 (N m^2)",
                f["torsion_stiffness"] > 0,
                f["torsion_stiffness"],
            ),
            ("skin_stiffness: must be >= 0 (N m)", f["skin_stiffness"] >= 0, f["skin_stiffness"]),
            (
                "structural_damping: must be in [0, 1)",
                (f["structural_damping"] >= 0) & (f["structural_damping"] < 1),
                f["structural_damping"],
            ),
            ("air_density: must be > 0 (kg/m^3)", f["air_density"] > 0, f["air_density"]),
            (
                "mach: must be in [0, 0.95] (Prandtl-Glauert)",
                (f["mach"] >= 0) & (f["mach"] <= 0.95),
                f["mach"],
            ),
            (
                "lift_slope_factor: must be in (0, 2]",
                (f["lift_slope_factor"] > 0) & (f["lift_slope_factor"] <= 2),
                f["lift_slope_factor"],
            ),
        ]
        if self.n_camber:
            checks.append(("camber_radii: must be > 0", f["camber_radii"] > 0, f["camber_radii"]))
            if self.camber_source == "frequency":
                checks.append(
                    (
                        "camber_frequency: must be > 0 (rad/s)",
                        f["camber_frequency"] > 0,
                        f["camber_frequency"],
                    )
                )
            else:
                checks += [
                    (
                        "rib_thickness: must be > 0 (m)",
                        f["rib_thickness"] > 0,
                        f["rib_thickness"],
                    ),
                    ("rib_modulus: must be > 0 (Pa)", f["rib_modulus"] > 0, f["rib_modulus"]),
                    (
                        "rib_poisson: must be in [0, 0.5)",
                        (f["rib_poisson"] >= 0) & (f["rib_poisson"] < 0.5),
                        f["rib_poisson"],
                    ),
                    ("rib_density: must be >= 0 (kg/m^3)", f["rib_density"] >= 0, f["rib_density"]),
                    (
                        "rib_width_fraction (rib width / pitch): must be in (0, 1]",
                        (f["rib_width_fraction"] > 0) & (f["rib_width_fraction"] <= 1),
                        f["rib_width_fraction"],
                    ),
                ]
        return checks

    def _fields_at_stations(self, xp) -> dict[str, Any]:
        names = [f.name for f in dataclasses.fields(self) if not f.metadata.get("static")]
        out = {n: xp.asarray(getattr(self, n), dtype=float) for n in names}
        # The section mass check needs the fields on one grid: the Gauss points.
        tables = beam_tables(self.n_elements, self.n_camber)
        for name in ("mass_per_span", "semi_chord", "cg_offset", "inertia_per_span"):
            out[name] = xp.asarray(_at_points(xp.asarray(getattr(self, name)), tables))
        return out

    def validate(self) -> Wing:
        """Check concrete values and shapes; return ``self``.

        Raises:
            ValueError: naming the first offending field and its allowed range.
        """
        if self.camber_source not in ("frequency", "ribs"):
            raise ValueError(
                f"camber_source: must be 'frequency' or 'ribs', got {self.camber_source!r}"
            )
        if self.n_elements < 1:
            raise ValueError(f"n_elements: must be >= 1, got {self.n_elements}")
        if self.n_modes is not None and self.n_modes < 1:
            raise ValueError(f"n_modes (--modes): must be >= 1, got {self.n_modes}")
        for name in STATION_FIELDS:
            if name == "camber_frequency":
                continue
            if jnp.ndim(getattr(self, name)) != 1:
                raise ValueError(f"{name}: expected one value per station (a 1-D array)")
        if (
            jnp.shape(self.camber_frequency)[-1:] != (self.n_camber,)
            or jnp.ndim(self.camber_frequency) != 2
        ):
            raise ValueError(
                f"camber_frequency: expected (stations, {self.n_camber}), one frequency per "
                f"camber mode, got shape {jnp.shape(self.camber_frequency)}"
            )
        if jnp.shape(self.camber_radii) != (self.n_camber,):
            raise ValueError(f"camber_radii: expected {self.n_camber} values (one per camber mode)")
        leaves = jax.tree_util.tree_leaves(self)
        if any(isinstance(x, jax.core.Tracer) for x in leaves):
            return self
        for leaf_name in (f.name for f in dataclasses.fields(self) if not f.metadata.get("static")):
            if not np.all(np.isfinite(np.asarray(getattr(self, leaf_name), dtype=float))):
                raise ValueError(f"{leaf_name}: every value must be finite")
        for message, ok, value in self._ranges(np):
            if not np.all(ok):
                bad = np.asarray(value)[~np.asarray(ok)] if np.ndim(value) else value
                raise ValueError(f"{message}, got {float(np.ravel(bad)[0]):g}")
        if self.uniform_chord and np.ptp(np.asarray(self.semi_chord)) > 0:
            raise ValueError("semi_chord: uniform_chord is set but the semi-chord varies")
        return self

    def valid_mask(self) -> Bool[Array, ""]:
        """Traced validity of every range (a boolean scalar)."""
        ok = jnp.asarray(True)
        for _, good, _ in self._ranges(jnp):
            ok = ok & jnp.all(good)
        return ok

    # -- the system ------------------------------------------------------------------
    def camber_stiffness_per_span(self, tables: BeamTables) -> Float[Array, "G N N"]:
        """The ribs' camber stiffness per span at the Gauss points (N per unit ``delta``)."""
        n = self.n_camber
        b = _at_points(self.semi_chord, tables)
        if self.camber_source == "frequency":
            m = _at_points(self.mass_per_span, tables)
            omega = _at_points(jnp.asarray(self.camber_frequency).T, tables).T  # (G, N)
            own = (m * b * b)[:, None] * jnp.asarray(self.camber_radii) * omega**2
            return own[:, :, None] * jnp.eye(n)
        unit = rib_camber_stiffness(
            self.camber_shapes, 1.0, self.rib_modulus, self.rib_poisson, semi_chord=1.0
        )
        t = _at_points(self.rib_thickness, tables)
        # K_plate scales as t^3 / b^3 (uniform chordwise thickness); delta = deflection / b.
        scale = t**3 / b * jnp.asarray(self.rib_width_fraction)
        return scale[:, None, None] * unit

    def rib_mass(self) -> Float[Array, ""]:
        """Mass of the rib plates (kg): ``int rho_r t 2b (width / pitch) dy``."""
        tables = beam_tables(self.n_elements, self.n_camber)
        t = _at_points(self.rib_thickness, tables)
        b = _at_points(self.semi_chord, tables)
        weight = jnp.asarray(self.semi_span) * jnp.asarray(tables.weights)
        return (
            jnp.asarray(self.rib_density)
            * jnp.asarray(self.rib_width_fraction)
            * jnp.sum(weight * t * 2.0 * b)
        )

    def finite_element_matrices(self) -> dict[str, Array]:
        """Dimensional matrices on the finite-element dofs (see :func:`_assemble`)."""
        return _assemble(self)

    def _reduction(self, mass: Array, stiffness: Array) -> tuple[Array, Array]:
        """The basis ``(d, n)`` from the system's coordinates to the finite-element dofs, and
        the kept beam modes' eigenvalues, of the finite-element ``mass`` and ``stiffness``
        (the latter in the system's time unit)."""
        tables = beam_tables(self.n_elements, self.n_camber)
        beam = np.asarray(tables.beam_dofs)
        camber = np.asarray(tables.camber_dofs)
        shapes, values = generalized_modes(mass[np.ix_(beam, beam)], stiffness[np.ix_(beam, beam)])
        nb = self.n_beam_modes
        basis = jnp.zeros((beam.size + camber.size, nb + camber.size))
        basis = basis.at[beam, :nb].set(shapes[:, :nb])
        basis = basis.at[camber, nb:].set(jnp.eye(camber.size))
        return basis, values[:nb]

    def nodal_basis(self) -> Float[Array, "d n"]:
        """Finite-element dofs per system coordinate (beam modes, then nodal camber)."""
        return self.system_and_basis()[1]

    def to_system(self) -> AeroelasticSystem:
        """The generic system: beam modes, then nodal camber; time ``1/omega_r``, speed
        ``U = V/(b_r omega_r)``."""
        return self.system_and_basis()[0]

    def system_and_basis(self) -> tuple[AeroelasticSystem, Float[Array, "d n"]]:
        """:meth:`to_system` and :meth:`nodal_basis` from one assembly and one reduction."""
        fe = _assemble(self)
        mass = fe["mass"]
        stiffness = fe["stiffness"] / self.frequency_unit() ** 2
        basis, values = self._reduction(mass, stiffness)
        nb = self.n_beam_modes

        def project(matrix: Array) -> Array:
            return basis.T @ matrix @ basis

        mass = project(mass)
        stiffness = project(stiffness)
        camber_frequencies = jnp.sqrt(jnp.diagonal(stiffness)[nb:] / jnp.diagonal(mass)[nb:])
        frequencies = jnp.concatenate([jnp.sqrt(jnp.maximum(values, 0.0)), camber_frequencies])
        g = jnp.broadcast_to(jnp.asarray(self.structural_damping, dtype=float), frequencies.shape)
        b_r = jax.lax.stop_gradient(jnp.asarray(self.semi_chord)[0])
        system = AeroelasticSystem(
            mass=mass,
            stiffness=stiffness,
            viscous_damping=equivalent_viscous_damping(g, mass, stiffness),
            hysteretic_damping=modal_hysteretic_damping(g, stiffness),
            apparent_mass=project(fe["apparent_mass"]),
            aero_damping=project(fe["aero_damping"]) * b_r,
            aero_stiffness=project(fe["aero_stiffness"]) * b_r**2,
            circulation=basis.T @ fe["circulation"] * b_r**2,
            downwash_rate=fe["downwash_rate"] @ basis / b_r,
            downwash_displacement=fe["downwash_displacement"] @ basis,
            wake_scale=fe["semi_chord"] / b_r,
            dof_frequencies=frequencies,
            dof_names=self.dof_names,
            reference_dof=None,
        )
        return (merge_wake_channels(system) if self.uniform_chord else system), basis


register_unchecked_pytree(Wing)


def _at_points(values: ArrayLike, tables: BeamTables) -> Array:
    """A station field at the Gauss points (linear between stations)."""
    values = jnp.asarray(values, dtype=float)
    interpolation = station_interpolation(values.shape[-1], tuple(tables.eta.tolist()))
    return values @ interpolation.T


def generalized_modes(mass: Array, stiffness: Array) -> tuple[Array, Array]:
    """Mass-normalised modes (columns) and eigenvalues of ``K phi = lambda M phi``, ascending.

    Cholesky of ``M`` and a symmetric ``eigh``: differentiable where the eigenvalues
    are distinct.
    """
    factor = jnp.linalg.cholesky(0.5 * (mass + mass.T))
    half = jax.scipy.linalg.solve_triangular(factor, stiffness, lower=True)
    reduced = jax.scipy.linalg.solve_triangular(factor, half.T, lower=True)
    values, vectors = jnp.linalg.eigh(0.5 * (reduced + reduced.T))
    shapes = jax.scipy.linalg.solve_triangular(factor.T, vectors, lower=False)
    return shapes, values


def _local_coordinates(wing: Wing, tables: BeamTables, a: Array, b: Array) -> Array:
    """``Q``: the strip's ``(zeta, theta, delta_n)`` per finite-element dof, ``(G, N + 2, d)``."""
    camber = jnp.asarray(tables.camber)
    at_axis = (
        jnp.stack([polyval(s, a) for s in wing.camber_shapes], axis=-1)
        if wing.n_camber
        else jnp.zeros(a.shape + (0,))
    )
    zeta = jnp.asarray(tables.deflection) / b[:, None] - jnp.einsum("gn,ngd->gd", at_axis, camber)
    rows = [zeta, jnp.asarray(tables.twist)] + [camber[n] for n in range(wing.n_camber)]
    return jnp.stack(rows, axis=1)


def _assemble(wing: Wing) -> dict[str, Array]:
    """Dimensional matrices on the finite-element dofs ``r`` (``w`` in m, the rest rad or 1).

    Returns ``mass`` (kg-like), ``stiffness``; ``apparent_mass`` (of ``r''``),
    ``aero_damping`` (of ``V r'``), ``aero_stiffness`` (of ``V^2 r``),
    ``circulation`` ``(d, G)`` (of ``V C[b D r' + V E r]``), ``downwash_rate``
    ``(G, d)`` (``b D``, metres), ``downwash_displacement`` ``(G, d)`` and the
    strips' ``semi_chord`` ``(G,)``.
    """
    tables = beam_tables(wing.n_elements, wing.n_camber)
    length = jnp.asarray(wing.semi_span, dtype=float)
    weight = length * jnp.asarray(tables.weights)
    b = _at_points(wing.semi_chord, tables)
    a = _at_points(wing.elastic_axis, tables)
    m = _at_points(wing.mass_per_span, tables)
    x_alpha = _at_points(wing.cg_offset, tables)
    r_alpha2 = _at_points(wing.inertia_per_span, tables) / (m * b * b)
    q = _local_coordinates(wing, tables, a, b)
    n = wing.n_camber
    if n:
        coupling, inertia = plate_camber_inertia(wing.camber_shapes, a)
        radii = jnp.asarray(wing.camber_radii, dtype=float)
        inertia = inertia + jnp.diag(radii - jnp.diagonal(inertia))
        inertia = jnp.broadcast_to(inertia, a.shape + (n, n))
    else:
        coupling, inertia = jnp.zeros(a.shape + (2, 0)), jnp.zeros(a.shape + (0, 0))
    section_mass = modal_mass(x_alpha, r_alpha2, coupling, inertia)

    def strip_integral(scale: Array, local: Array) -> Array:
        return jnp.einsum("g,gid,gij,gje->de", weight * scale, q, local, q)

    def gram(scale: Array, table: ArrayLike) -> Array:
        return jnp.einsum("g,gd,ge->de", weight * scale, table, table)

    stiffness = gram(_at_points(wing.bending_stiffness, tables) / length**4, tables.curvature)
    stiffness += gram(_at_points(wing.torsion_stiffness, tables) / length**2, tables.twist_rate)
    if n:
        camber_q = q[:, 2:, :]
        k_delta = wing.camber_stiffness_per_span(tables)
        stiffness += jnp.einsum("g,gid,gij,gje->de", weight, camber_q, k_delta, camber_q)
        skin = _at_points(wing.skin_stiffness, tables) / length**2
        for i in range(n):
            stiffness += gram(skin, tables.camber_rate[i])
    aero = modal_aero(
        1.0, modal_chebyshev_rows(wing.camber_shapes, a), modal_degree(wing.camber_shapes)
    )
    pi_rho = math.pi * jnp.asarray(wing.air_density, dtype=float)
    mach = jnp.asarray(wing.mach, dtype=float)
    lift = _at_points(wing.lift_slope_factor, tables) / jnp.sqrt(1.0 - mach * mach)
    return dict(
        mass=strip_integral(m * b * b, section_mass),
        stiffness=stiffness,
        apparent_mass=strip_integral(pi_rho * b**4, aero.apparent_mass),
        aero_damping=strip_integral(pi_rho * b**3, aero.damping),
        aero_stiffness=strip_integral(pi_rho * b**2, aero.stiffness),
        circulation=jnp.einsum("g,gid,gi->dg", weight * pi_rho * b * b * lift, q, aero.circulation),
        downwash_rate=jnp.einsum("g,gi,gid->gd", b, aero.downwash_rate, q),
        downwash_displacement=jnp.einsum("gi,gid->gd", aero.downwash_displacement, q),
        semi_chord=b,
    )


def _stations(name: str, value: Any) -> Array:
    array = jnp.atleast_1d(jnp.asarray(value, dtype=float))
    if array.ndim != 1 or array.shape[0] < 1:
        raise ValueError(f"{name}: expected a number or a 1-D array of station values")
    return array


def wing(
    semi_span: ArrayLike,
    semi_chord: ArrayLike,
    elastic_axis: ArrayLike,
    mass_per_span: ArrayLike,
    cg_offset: ArrayLike,
    inertia_per_span: ArrayLike,
    bending_stiffness: ArrayLike,
    torsion_stiffness: ArrayLike,
    *,
    camber_modes: int = 0,
    camber_shapes: Sequence[Sequence[float]] | None = None,
    camber_frequency: ArrayLike | None = None,
    rib_thickness: ArrayLike | None = None,
    rib_modulus: ArrayLike = 70e9,
    rib_poisson: ArrayLike = 0.3,
    rib_density: ArrayLike = 2700.0,
    rib_width_fraction: ArrayLike = 1.0,
    camber_radii: ArrayLike | None = None,
    skin_stiffness: ArrayLike = 0.0,
    structural_damping: ArrayLike = 0.0,
    air_density: ArrayLike = 1.225,
    mach: ArrayLike = 0.0,
    lift_slope_factor: ArrayLike = 1.0,
    n_elements: int = 16,
    n_modes: int | None = 8,
) -> Wing:
    """A checked :class:`Wing` (SI units; spanwise fields: a number or root-to-tip stations).

    Args:
        semi_span .. torsion_stiffness: see :class:`Wing`.
        camber_modes: camber modes per rib ``N`` (0: rigid ribs); Legendre ``psi_2 ...``
            unless ``camber_shapes`` are given.
        camber_frequency: ``omega_n`` (rad/s): a number (every mode), ``(N,)``, or
            ``(stations, N)``. Give this or ``rib_thickness``.
        rib_thickness: rib plate thickness ``t(y)`` (m); the camber stiffness then comes
            from the plate (``rib_modulus``, ``rib_poisson``, ``rib_width_fraction``).
        rib_density: rib plate density, for :meth:`Wing.rib_mass`.
        camber_radii: ``r_n^2`` (default: the thin uniform plate's, ``4/45, 4/175, ...``).
        skin_stiffness: spanwise camber coupling ``S(y)`` (N m).
        structural_damping: hysteretic ``g``.
        air_density, mach: the flight condition (``mach`` for Prandtl-Glauert only).
        lift_slope_factor: 3-D correction of the circulatory lift, per station.
        n_elements: beam elements; n_modes: bending-torsion modes kept (``None``: all).

    Raises:
        ValueError: naming the field and its allowed range.
    """
    if camber_shapes is not None:
        shapes = tuple(tuple(float(c) for c in s) for s in camber_shapes)
        if any(len(s) < 3 for s in shapes):
            raise ValueError("camber_shapes: every shape must be a polynomial of degree >= 2")
    else:
        if not isinstance(camber_modes, int) or not 0 <= camber_modes <= 8:
            raise ValueError(f"camber_modes: must be an integer in [0, 8], got {camber_modes!r}")
        shapes = legendre_camber_shapes(camber_modes) if camber_modes else ()
    n = len(shapes)
    if n and (camber_frequency is None) == (rib_thickness is None):
        raise ValueError(
            "ribs: give exactly one of camber_frequency and rib_thickness for camber modes"
        )
    source = "ribs" if rib_thickness is not None else "frequency"
    if camber_frequency is None:
        frequency = jnp.ones((1, n))
    else:
        frequency = jnp.asarray(camber_frequency, dtype=float)
        if frequency.ndim == 0:
            frequency = jnp.full((1, n), frequency)
        elif frequency.ndim == 1:
            if frequency.shape[0] != n:
                raise ValueError(
                    f"camber_frequency: expected one value per camber mode ({n}), "
                    f"got {frequency.shape[0]}"
                )
            frequency = frequency[None, :]
    if camber_radii is None:
        radii = jnp.diagonal(plate_camber_inertia(shapes, 0.0)[1]) if n else jnp.zeros(0)
    else:
        radii = jnp.broadcast_to(jnp.asarray(camber_radii, dtype=float), (n,))
    chord = _stations("semi_chord", semi_chord)
    concrete = not isinstance(chord, jax.core.Tracer)
    check_range("semi_span", semi_span, 0.0)
    result = Wing(
        semi_span=jnp.asarray(semi_span, dtype=float),
        semi_chord=chord,
        elastic_axis=_stations("elastic_axis", elastic_axis),
        mass_per_span=_stations("mass_per_span", mass_per_span),
        cg_offset=_stations("cg_offset", cg_offset),
        inertia_per_span=_stations("inertia_per_span", inertia_per_span),
        bending_stiffness=_stations("bending_stiffness", bending_stiffness),
        torsion_stiffness=_stations("torsion_stiffness", torsion_stiffness),
        camber_frequency=frequency,
        rib_thickness=_stations("rib_thickness", 1.0 if rib_thickness is None else rib_thickness),
        rib_modulus=jnp.asarray(rib_modulus, dtype=float),
        rib_poisson=jnp.asarray(rib_poisson, dtype=float),
        rib_density=jnp.asarray(rib_density, dtype=float),
        rib_width_fraction=jnp.asarray(rib_width_fraction, dtype=float),
        camber_radii=radii,
        skin_stiffness=_stations("skin_stiffness", skin_stiffness),
        structural_damping=jnp.asarray(structural_damping, dtype=float),
        air_density=jnp.asarray(air_density, dtype=float),
        mach=jnp.asarray(mach, dtype=float),
        lift_slope_factor=_stations("lift_slope_factor", lift_slope_factor),
        n_elements=int(n_elements),
        n_modes=None if n_modes is None else int(n_modes),
        camber_shapes=shapes,
        camber_source=source,
        uniform_chord=bool(concrete and np.ptp(np.asarray(chord)) == 0.0),
    )
    return result.validate()


def mode_fields(
    wing: Wing, coordinates: ArrayLike, basis: ArrayLike | None = None
) -> tuple[Float[Array, " e1"], Array, Array, Array]:
    """Spanwise fields of modes given on the system's coordinates (real or complex).

    Args:
        wing: the wing.
        coordinates: one mode ``(n,)`` or several ``(m, n)`` on the system's coordinates
            (e.g. :attr:`WingFlutter.mode`).
        basis: the wing's :meth:`Wing.nodal_basis`, when the caller has it already.

    Returns:
        ``node_y`` (m, root included, ``(e + 1,)``), and at those nodes the bending
        deflection ``w`` (m), the twist ``theta`` (rad) and the camber ``delta``
        ``(..., N, e + 1)``, each with the modes' leading shape.
    """
    vectors = jnp.asarray(coordinates)
    basis = wing.nodal_basis() if basis is None else jnp.asarray(basis)
    nodal = vectors @ basis.T  # finite-element dofs
    e, n_camber = wing.n_elements, wing.n_camber
    lead = nodal.shape[:-1]
    per_node = nodal[..., 1:].reshape(lead + (e, 4 + n_camber))
    zero = jnp.zeros(lead + (1,), dtype=nodal.dtype)
    return (
        jnp.linspace(0.0, 1.0, e + 1) * wing.semi_span,
        jnp.concatenate([zero, per_node[..., 0]], axis=-1),
        jnp.concatenate([zero, per_node[..., 2]], axis=-1),
        jnp.concatenate(
            [
                jnp.zeros(lead + (n_camber, 1), dtype=nodal.dtype),
                jnp.swapaxes(per_node[..., 4:], -1, -2),
            ],
            axis=-1,
        ),
    )
