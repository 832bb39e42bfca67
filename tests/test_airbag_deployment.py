"""The whole bag in a plant: free deployment calibration, conservation, contact coupling."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import deploy_at_soft_ball

from oopdrake.scenario import load_scenario
from oopdrake.simulate import run_scenario

FREE = "scenarios/free_deployment.yaml"
PLATE = ("directives=[{add_directives: {file: package://oopdrake/directives/"
         "free_deployment.dmd.yaml}}, {add_model: {name: plate, file: "
         "package://oopdrake/sdf/rigid_plate.sdf}}, {add_weld: {parent: world, "
         "child: plate::plate, X_PC: {translation: [%g, 0, 0.9]}}}]")


@pytest.fixture(scope="module")
def free():
    return run_scenario(load_scenario(FREE))


@pytest.fixture(scope="module")
def blocked():
    """The same bag, as the plain column of panels (no side-wall spill), deploying against a
    rigid plate 8 cm from the wall (the spread bag on a plate: tests/test_spill.py)."""
    return run_scenario(load_scenario(FREE, [PLATE % 0.08, "airbag.spill=none"]))


def test_free_deployment_matches_the_study_bag(free):
    """docs/study.md §3: full at ~20 ms (± 2 ms), peak 168 kPa absolute (± 10 kPa)."""
    m = free.metrics
    assert free.status == "ok"
    assert m["bag_full_volume_m3"] == pytest.approx(3.44e-3, rel=1e-9)
    assert 0.018 <= m["bag_time_to_full_s"] <= 0.022
    assert 158e3 <= m["bag_peak_pressure_pa"] <= 178e3


def test_free_deployment_conserves_mass_and_energy(free):
    m = free.metrics
    assert m["bag_mass_balance_rel_error"] < 1e-6
    assert m["bag_energy_balance_rel_error"] < 1e-5
    ch = free.channels
    # The logged cumulative inflow equals the exact integral of the inflator curve.
    from oopdrake.bag.systems import inflow_curve

    curve = inflow_curve(load_scenario(FREE))
    t_end = ch["time_s"].iloc[-1]
    assert ch["bag_mass_in_cum_kg"].iloc[-1] == pytest.approx(curve.mass_between(0.0, t_end),
                                                               rel=1e-6)
    # Mass in bag = initial + in − out, sample by sample.
    m0 = ch["bag_gas_mass_kg"].iloc[0]
    residual = ch["bag_gas_mass_kg"] - m0 - ch["bag_mass_in_cum_kg"] + ch["bag_mass_out_cum_kg"]
    assert np.max(np.abs(residual)) < 1e-6 * ch["bag_mass_in_cum_kg"].iloc[-1]


def test_free_deployment_is_physical(free):
    ch = free.channels
    assert (ch["bag_pressure_pa"] > 0.5 * 101_300).all()
    assert (ch["bag_temperature_k"] > 250).all()
    # Straps hold the depth: no panel travels more than a few % past the strap, and at the
    # end of the inflow every panel stands at it: the unobstructed face reaches its
    # strap-limited shape, the column, and never spills sideways.
    travel = ch.filter(like="_travel_m")
    assert travel.to_numpy().max() < 0.18 * 1.05
    full = ch["time_s"] >= 0.03
    assert travel[full].to_numpy().min() > 0.95 * 0.18
    assert (ch["bag_spill_volume_m3"] == 0.0).all()
    # The bag deflates through the fabric once the inflator is spent.
    assert ch["bag_pressure_pa"].iloc[-1] < 0.5 * (free.metrics["bag_peak_pressure_pa"] + 101_300)


def test_contact_pushes_panels_back_and_raises_pressure(free, blocked):
    """The coupling of the model: an obstacle limits the volume, so the pressure rises."""
    assert blocked.status == "ok"
    assert blocked.metrics["bag_peak_volume_m3"] < 0.6 * free.metrics["bag_peak_volume_m3"]
    assert blocked.metrics["bag_peak_pressure_pa"] > free.metrics["bag_peak_pressure_pa"] + 20e3
    # Panels stop near the plate (8 cm), not at the straps (18 cm).
    assert blocked.channels.filter(like="_travel_m").to_numpy().max() < 0.095
    # Contact blocks fabric: the leaking area drops while the bag presses on the plate.
    assert blocked.channels["bag_blocked_area_m2"].max() > 0.5 * 0.16 * 0.12
    assert blocked.metrics["bag_mass_balance_rel_error"] < 1e-6


def test_panel_grid_does_not_change_the_free_bag(free):
    """The twelve straps are shared over the panels: a 3 × 4 free bag fills like the 10 × 13 one.

    Per-panel strap stiffness scales as 12 / n, so the strap stretch under the same pressure,
    and with it the full volume, the time to full and the peak pressure, match.
    """
    panels = r"^panel_\d+_travel_m$"
    assert free.channels.filter(regex=panels).shape[1] == 130  # the 10 × 13 default
    fine = free
    coarse = run_scenario(load_scenario(FREE, ["airbag.panel_rows=3", "airbag.panel_cols=4"]))
    assert coarse.status == "ok"
    for key, rel in (("bag_time_to_full_s", 0.02), ("bag_peak_pressure_pa", 0.005),
                     ("bag_peak_volume_m3", 0.005)):
        assert fine.metrics[key] == pytest.approx(coarse.metrics[key], rel=rel), key
    stretch = [r.channels.filter(regex=panels).to_numpy().max() - 0.18 for r in (coarse, fine)]
    assert stretch[1] == pytest.approx(stretch[0], rel=0.1)


def test_strap_stiffness_is_shared_over_the_panels():
    from oopdrake.bag.layout import BagLayout
    from oopdrake.bag.membrane import MembraneProperties, panel_strap_stiffness_n_per_m

    props = MembraneProperties()
    coarse, fine = (BagLayout(rows=r, cols=c, width_m=0.16, height_m=0.1194, strap_length_m=0.18)
                    for r, c in ((3, 4), (6, 8)))
    # 3 × 4: one 18 kN strap per panel, k = EA / L = 1e5 N/m.
    assert panel_strap_stiffness_n_per_m(coarse, props) == pytest.approx(18_000 / 0.18)
    assert (fine.n_panels * panel_strap_stiffness_n_per_m(fine, props)
            == pytest.approx(coarse.n_panels * panel_strap_stiffness_n_per_m(coarse, props)))


def test_panels_push_a_soft_body_only_along_the_axis_plus_friction(soft_ball):
    """A membrane pushes along its face normal, plus friction: against a soft ball off the bag's
    centre (its round side across the panels, flesh-like 300 kPa) no panel pushes across the
    deployment axis beyond the friction cone. Rigid contact boxes failed this: sunk into the
    soft field, their side walls pushed sideways."""

    from oopdrake.bag.membrane import combined_friction

    axis = np.array([1.0, 0.0, 0.0])  # the wall's bag deploys along world +x
    worst_excess, peak_axial = [0.0], [0.0]

    def watch(built, simulator):
        plant, inspector = built.plant, built.scene_graph.model_inspector()
        panels = {body.index() for body in built.bag.panel_bodies(plant)}
        plant_context = plant.GetMyContextFromRoot(simulator.get_context())

        def monitor(context):
            results = plant.get_contact_results_output_port().Eval(plant_context)
            axial_sum = 0.0
            for k in range(results.num_hydroelastic_contacts()):
                info = results.hydroelastic_contact_info(k)
                s = info.contact_surface()
                ids = (s.id_M(), s.id_N())
                bodies = [plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index()
                          for g in ids]
                assert sum(b in panels for b in bodies) == 1  # a panel on the ball
                mu = combined_friction(inspector, *ids)
                F = info.F_Ac_W().translational()
                axial = abs(F @ axis)
                off = np.linalg.norm(F - (F @ axis) * axis)
                worst_excess[0] = max(worst_excess[0], off - mu * axial - 1e-9 * (1 + axial))
                axial_sum += axial
            peak_axial[0] = max(peak_axial[0], axial_sum)
        return monitor

    deploy_at_soft_ball(soft_ball, watch)
    assert peak_axial[0] > 200.0  # the bag does press the ball
    assert worst_excess[0] <= 0.0


def test_a_panel_is_in_place_once_out_or_on_something_and_stays_so():
    """in_place_fraction latches each panel from firing on: out (95 % of its strap) or
    touching; touches before firing do not count."""
    import pandas as pd

    from oopdrake.bag.layout import BagLayout
    from oopdrake.bag.metrics import in_place_fraction

    layout = BagLayout(rows=1, cols=3, strap_length_m=0.2)
    t = np.array([0.0, 0.01, 0.02, 0.03, 0.04])
    channels = pd.DataFrame({
        "time_s": t,
        "panel_0_travel_m": [0.0, 0.0, 0.19, 0.10, 0.05],   # out at 0.02 s, then pushed back
        "panel_1_travel_m": [0.0, 0.0, 0.0, 0.05, 0.05],
        "panel_2_travel_m": [0.0, 0.0, 0.0, 0.15, 0.18],    # stalls short of its strap
        "panel_0_blocked_m2": [0.0] * 5,
        "panel_1_blocked_m2": [1e-4, 0.0, 0.0, 2e-5, 0.0],  # touched before firing, then at 0.03
        "panel_2_blocked_m2": [0.0] * 5,
    })
    fraction = in_place_fraction(channels, layout, fire_time_s=0.01)
    assert np.allclose(fraction, [0.0, 0.0, 1 / 3, 2 / 3, 2 / 3])


def test_the_bag_is_in_place_when_full_or_on_a_plate_and_not_when_it_stalls(free, blocked):
    """The free bag is in place (95 % of its panels out or on something) by the time it is
    full; on a plate 8 cm out its panels touch it sooner; an inflator too weak to fill the
    bag leaves it short by 35 ms."""
    m = free.metrics
    assert m["bag_in_place_fraction_35ms"] == 1.0
    assert m["bag_time_to_full_s"] - 0.002 <= m["bag_time_in_place_s"] <= 0.025
    assert blocked.metrics["bag_time_in_place_s"] < m["bag_time_in_place_s"]
    weak = run_scenario(load_scenario(FREE, ["airbag.mass_flow_scale=0.3",
                                             "duration_s=0.05"])).metrics
    assert weak["bag_in_place_fraction_35ms"] < 0.95
    assert np.isnan(weak["bag_time_in_place_s"])
