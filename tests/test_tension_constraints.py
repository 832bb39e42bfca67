"""The face tension past the explicit step's limit, carried by compliant distance constraints
(oopdrake.bag.tension_constraints): the constraints' geometry, the split of the load, and a
bag draped over a plate at a step whose explicit limit would cap the tension."""

from __future__ import annotations

import numpy as np
import pytest

import oopdrake.bag.membrane as membrane
from oopdrake.bag.membrane import face_tension_forces_n, linear_face_tension_forces_n
from oopdrake.scenario import load_scenario

FREE = "scenarios/free_deployment.yaml"
#: The free-deployment bag against a rigid plate 8 cm off its wall (as tests/test_spill.py).
PLATE = ("directives=[{add_directives: {file: package://oopdrake/directives/"
         "free_deployment.dmd.yaml}}, {add_model: {name: plate, file: "
         "package://oopdrake/sdf/rigid_plate.sdf}}, {add_weld: {parent: world, "
         "child: plate::plate, X_PC: {translation: [0.08, %s, 0.9]}}}]")


def _run(step_s: float, plate_y_m: float, implicit: bool = True):
    """The sealed bag (its pressure held) until 30 ms after firing against the plate moved to
    world y (its edge across the face)."""
    from oopdrake.simulate import run_scenario

    saved = membrane.implicit_tension_supported
    if not implicit:  # a plant without the constraints: the explicit load, capped
        membrane.implicit_tension_supported = lambda plant: False
    try:
        scenario = load_scenario(FREE, [PLATE % plate_y_m, "duration_s=0.05",
                                        "airbag.fabric_permeability=0",
                                        f"plant.time_step={step_s}"])
        return run_scenario(scenario)
    finally:
        membrane.implicit_tension_supported = saved


def test_the_constraints_are_the_small_slope_part_of_the_face_pull():
    """Explicit load + the constraints' linear spring = the whole Laplace pull of the face,
    and the explicit rest never stiffens the face (its slope is never positive)."""
    from oopdrake.bag.layout import BagLayout
    from oopdrake.bag.membrane import FaceCoupling

    layout = BagLayout(rows=6, cols=8)
    coupling = FaceCoupling.of(layout)
    spring_per_tension = coupling.edge_m / coupling.span_m
    rng = np.random.default_rng(3)
    tension = 4000.0
    for scale in (1e-4, 1e-2, 0.2):
        q = rng.uniform(0.0, scale, layout.n_panels)
        whole = face_tension_forces_n(coupling, q, tension)
        linear = linear_face_tension_forces_n(coupling, q, tension)
        rest = whole - linear
        # Small slopes s (here below 0.01): the rest is s²/2 of the pull, third order in s.
        if scale == 1e-4:
            assert np.max(np.abs(rest)) < 1e-4 * np.max(np.abs(whole))
        # The rest's own stiffness −∂rest_i/∂q_i: never positive (a softening) and never
        # larger in size than the constraints' spring on that panel, Σ T·l/h.
        dq = 1e-7
        for i in rng.choice(layout.n_panels, 5, replace=False):
            bumped = q.copy()
            bumped[i] += dq
            stiffness = -(face_tension_forces_n(coupling, bumped, tension)
                          - linear_face_tension_forces_n(coupling, bumped, tension) - rest)[i] / dq
            spring = tension * spring_per_tension[(coupling.i == i) | (coupling.j == i)].sum()
            assert -spring * (1 + 1e-6) <= stiffness <= 1e-6 * spring


def test_constraint_points_differ_only_along_the_axis_so_their_length_is_the_travel_step():
    """Each constraint's two points stay on one line along the deployment axis: its length
    is free length + q_j − q_i at any travels."""
    from pydrake.systems.framework import DiagramBuilder

    from oopdrake.simulate import add_models

    scenario = load_scenario(FREE, [])
    models = add_models(DiagramBuilder(), scenario)
    plant, bag = models.plant, models.bag
    constraints = bag.tension_constraints
    assert constraints is not None
    ii, jj, _ = bag.layout.neighbour_pairs()
    assert len(constraints.ids) == len(ii)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    q = rng.uniform(0.002, 0.18, bag.layout.n_panels)
    for joint, qi in zip(bag.joints, q, strict=True):
        joint.set_translation(context, qi)
    world = plant.world_frame()
    for (a, p_P, b, p_Q), i, j in zip(constraints.params, ii, jj, strict=True):
        P = plant.CalcPointsPositions(context, plant.get_body(a).body_frame(), p_P, world)
        Q = plant.CalcPointsPositions(context, plant.get_body(b).body_frame(), p_Q, world)
        assert np.linalg.norm(Q - P) == pytest.approx(
            constraints.free_length_m + q[j] - q[i], abs=1e-12)


@pytest.fixture(scope="module")
def drapes():
    """The bag on the plate whose edge crosses its face: at 5e-5 s (the tension explicit
    throughout), at 2e-4 s with the excess implicit, and at 2e-4 s capped."""
    y = 0.2 + 0.0237
    return {"fine": _run(5e-5, y), "implicit": _run(2e-4, y),
            "capped": _run(2e-4, y, implicit=False)}


def _face(result) -> np.ndarray:
    n = sum(c.startswith("panel_") and c.endswith("_travel_m") for c in result.channels.columns)
    return result.channels[[f"panel_{i}_travel_m" for i in range(n)]].to_numpy()[-1]


def test_at_a_long_step_the_implicit_tension_keeps_the_fine_steps_face(drapes):
    """At 2e-4 s the explicit limit (39 kPa gauge on this grid) caps the face tension of the
    166 kPa bag; with the excess in the constraints nothing is capped and the draped face
    is the 5e-5 s run's, where the capped face hangs slack off the plate's edge."""
    fine, implicit, capped = drapes["fine"], drapes["implicit"], drapes["capped"]
    for r in drapes.values():
        assert r.status == "ok", r.reason
    assert capped.metrics["bag_face_tension_capped_s"] > 0.02
    assert implicit.metrics["bag_face_tension_capped_s"] == 0.0
    assert fine.metrics["bag_face_tension_capped_s"] == 0.0
    err_implicit = np.max(np.abs(_face(implicit) - _face(fine)))
    err_capped = np.max(np.abs(_face(capped) - _face(fine)))
    print(f"face off the 5e-5 s run: implicit {err_implicit * 1e3:.2f} mm, "
          f"capped {err_capped * 1e3:.2f} mm")
    assert err_implicit < 0.25 * err_capped
    assert implicit.metrics["bag_peak_pressure_pa"] == pytest.approx(
        fine.metrics["bag_peak_pressure_pa"], rel=0.01)
