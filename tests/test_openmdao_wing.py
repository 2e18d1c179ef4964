"""The wing's OpenMDAO component (opt/openmdao_wing.py): partials against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

om = pytest.importorskip("openmdao.api")

from jaxflutter.models.wing import wing  # noqa: E402
from opt.openmdao_wing import WingFlutterComponent  # noqa: E402

from .wing_reference import GOLAND as GOLAND_WING  # noqa: E402

GOLAND = {
    k: v
    for k, v in GOLAND_WING.items()
    if k in ("semi_span", "semi_chord", "elastic_axis", "cg_offset", "inertia_per_span")
}


@pytest.mark.slow
def test_check_partials_clean():
    """OpenMDAO's check_partials: JAX partials equal central differences (relative 1e-4)."""
    stations = np.ones(3)
    w = wing(**GOLAND, mass_per_span=35.71 * stations, bending_stiffness=9.77e6 * stations,
             torsion_stiffness=0.987e6 * stations, camber_modes=1,
             rib_thickness=0.02 * stations, rib_width_fraction=0.25, structural_damping=0.02,
             n_elements=6, n_modes=4)  # fmt: skip
    prob = om.Problem(reports=False)
    prob.model.add_subsystem(
        "flutter",
        WingFlutterComponent(wing=w, altitudes=[0.0, 8000.0], dive_speed_eas=100.0),
        promotes=["*"],
    )
    prob.setup(force_alloc_complex=False)
    prob.run_model()
    assert np.all(np.isfinite(prob["flutter_eas"]))
    data = prob.check_partials(method="fd", form="central", step=1e-6, step_calc="rel_avg",
                               out_stream=None)  # fmt: skip
    for (out, name), entry in data["flutter"].items():
        analytic = np.asarray(entry["J_fwd"])
        fd = np.asarray(entry["J_fd"])
        scale = max(float(np.max(np.abs(fd))), 1e-12)
        assert np.max(np.abs(analytic - fd)) <= 1e-4 * scale, (out, name)
