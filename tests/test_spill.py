"""Side-wall spill (oopdrake.bag.spill): the lobes' fabric geometry, their loads as the pressure
work of their volume, when they open, and a bag pressed on a plate and on a ball."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oopdrake.bag.layout import BagLayout
from oopdrake.bag.membrane import BagGeometry
from oopdrake.bag.spill import SpillGeometry, lobe_area_m2_per_m, lobe_contact_width_m
from oopdrake.errors import UserError
from oopdrake.gas.model import AMBIENT_PRESSURE_PA
from oopdrake.scenario import load_scenario

L = 0.18
FREE = "scenarios/free_deployment.yaml"
#: Index of the lobes' contact area in BagGeometry's log.
LOBE_AREA = BagGeometry.LOG_CHANNELS.index("bag_spill_area_m2")


@pytest.mark.parametrize(("rows", "cols"), [(1, 1), (3, 4), (10, 13)])
def test_boundary_segments_go_round_the_footprint_once(rows, cols):
    layout = BagLayout(rows=rows, cols=cols)
    panel, edge, normal = layout.boundary_segments()
    assert edge.sum() == pytest.approx(2.0 * (layout.width_m + layout.height_m), rel=1e-12)
    # Each outward normal points from its panel's centre past the footprint's edge.
    centres = layout.panel_centres_m()[panel]
    reach = np.abs(centres + 0.5 * normal * [layout.panel_width_m, layout.panel_height_m])
    assert np.allclose(np.max(reach * np.abs(normal) / [layout.width_m / 2, layout.height_m / 2],
                              axis=1), 1.0)
    r, c = np.divmod(panel, cols)
    assert np.all((r == 0) | (r == rows - 1) | (c == 0) | (c == cols - 1))
    assert len(panel) == 2 * (rows + cols)


def test_an_open_lobe_is_a_stadium_of_the_slack_side_wall():
    """Flat part f out along the obstacle, a half circle of diameter q, f back along the mount:
    2·f + π·q/2 = L, cross-section q·f + π·q²/8, and ∂g/∂q = f (the contact width)."""
    q = np.linspace(0.0, 2.0 * L / math.pi, 50)
    f = lobe_contact_width_m(q, L)
    assert np.allclose(2.0 * f + 0.5 * math.pi * q, L, rtol=0, atol=1e-12)
    assert np.allclose(lobe_area_m2_per_m(q, L), q * f + math.pi * q * q / 8.0, atol=1e-15)
    # Past the half circle the lobe closes: g falls to 0 at q = L, smoothly from q* on.
    q_all = np.linspace(0.0, 1.2 * L, 2001)
    g = lobe_area_m2_per_m(q_all, L)
    assert g.min() >= 0.0 and lobe_area_m2_per_m(np.array([L]), L)[0] == pytest.approx(0.0)
    assert g.max() == pytest.approx(L * L / (2.0 * math.pi), rel=1e-6)
    h = 1e-7
    inside = (q_all > h) & (q_all < L - h)
    numeric = (lobe_area_m2_per_m(q_all + h, L) - lobe_area_m2_per_m(q_all - h, L)) / (2 * h)
    assert np.allclose(lobe_contact_width_m(q_all, L)[inside], numeric[inside], atol=1e-6)
    assert np.all(lobe_contact_width_m(q_all[q_all > L], L) == 0.0)


def _geometry_and_state(seed: int = 5) -> tuple[SpillGeometry, np.ndarray, np.ndarray,
                                                np.ndarray]:
    layout = BagLayout(rows=4, cols=5, strap_length_m=L)
    geometry = SpillGeometry.of(layout, 0.25)
    rng = np.random.default_rng(seed)
    state = np.concatenate([rng.uniform(0.0, 1.0, geometry.n),
                            rng.uniform(-50.0, 50.0, geometry.n)])
    q = rng.uniform(0.0, L, layout.n_panels)
    v = rng.uniform(-5.0, 5.0, layout.n_panels)
    return geometry, state, q, v


def test_lobe_loads_are_the_pressure_work_of_their_volume():
    """Δp·∂V/∂q on each panel and dV/dt both match finite differences of the lobes' volume,
    so the gas's p·dV work is the work the lobes do on the panels and on themselves."""
    geometry, state, q, v = _geometry_and_state()
    grad = geometry.volume_gradient_m2(state, q)
    h = 1e-7
    for i in range(len(q)):
        dq = np.zeros_like(q)
        dq[i] = h
        numeric = (geometry.volume_m3(state, q + dq) - geometry.volume_m3(state, q - dq)) / (2 * h)
        assert grad[i] == pytest.approx(numeric, abs=1e-9)
    assert np.count_nonzero(grad) > 0
    dt = 1e-8
    phi, rate = geometry.split(state)
    ahead = np.concatenate([phi + dt * rate, rate])
    behind = np.concatenate([phi - dt * rate, rate])
    numeric = (geometry.volume_m3(ahead, q + dt * v) - geometry.volume_m3(behind, q - dt * v)) / (
        2 * dt)
    assert geometry.dvdt_m3_per_s(state, q, v) == pytest.approx(numeric, rel=1e-6)


def test_a_lobe_opens_only_where_its_edge_is_held_and_stays_open():
    layout = BagLayout(rows=4, cols=5, strap_length_m=L)
    geometry = SpillGeometry.of(layout, 0.25)
    q = np.full(layout.n_panels, 0.05)
    state = np.zeros(geometry.state_size)
    free = np.zeros(geometry.n_samples, dtype=bool)
    for _ in range(2000):  # 0.1 s at 60 kPa, nothing held: the free bag keeps its column
        state = geometry.step(state, q, free, 60e3, 5e-5)
    assert not state.any()
    corner = geometry.panel == 0  # the corner panel's two segments, held along their length
    held = corner[geometry.sample_segment]
    for _ in range(100):  # 5 ms
        state = geometry.step(state, q, held, 60e3, 5e-5)
    phi, _ = geometry.split(state)
    assert np.array_equal(np.nonzero(phi)[0], np.nonzero(corner)[0])
    assert np.all(phi[corner] == 1.0)
    for _ in range(100):  # the obstacle gone: the open lobe is still a pressurised volume
        state = geometry.step(state, q, free, 60e3, 5e-5)
    assert np.all(geometry.split(state)[0][corner] == 1.0)
    assert np.array_equal(geometry.held(state), held)
    # The fabric draws an open lobe shut as its face edge reaches the strap length.
    full = np.concatenate([np.ones(geometry.n), np.zeros(geometry.n)])
    depths = [geometry.volume_m3(full, np.full(layout.n_panels, d))
              for d in (2 * L / math.pi, 0.9 * L, L)]
    assert depths[0] > depths[1] > depths[2] == 0.0


@pytest.mark.parametrize(("rows", "cols"), [(1, 1), (3, 4), (10, 13), (20, 26)])
def test_edge_samples_are_evenly_spaced_on_every_segment(rows, cols):
    """The points at which the cover of the edge is tested lie on the footprint's boundary,
    at most EDGE_SAMPLE_SPACING_M apart, evenly over each segment."""
    from oopdrake.bag.spill import EDGE_SAMPLE_SPACING_M

    layout = BagLayout(rows=rows, cols=cols)
    geometry = SpillGeometry.of(layout, 0.25)
    x, y = np.abs(geometry.sample_xy_m).T
    on_x = np.isclose(x, 0.5 * layout.width_m, rtol=0, atol=1e-12)
    on_y = np.isclose(y, 0.5 * layout.height_m, rtol=0, atol=1e-12)
    assert np.all(on_x | on_y)
    counts = np.bincount(geometry.sample_segment, minlength=geometry.n)
    assert np.all(geometry.edge_m / counts <= EDGE_SAMPLE_SPACING_M + 1e-12)
    assert np.all(geometry.edge_m / (counts + 1) < EDGE_SAMPLE_SPACING_M)


@pytest.mark.parametrize(("rows", "cols"), [(4, 5), (8, 10), (13, 17)])
def test_lobes_open_along_the_held_edge_whatever_the_grid(rows, cols):
    """A body over a corner of the face, past the footprint's edge: the lobes open along the
    stretch of edge it holds, so at one depth they hold g(q) × that length on every grid
    (a coarse edge panel held at one end does not open its whole edge), to the sampling."""
    from oopdrake.bag.spill import EDGE_SAMPLE_SPACING_M

    layout = BagLayout(rows=rows, cols=cols, strap_length_m=L)
    geometry = SpillGeometry.of(layout, 0.25)
    w, h = layout.width_m, layout.height_m
    x1, y1 = -0.5 * w + 0.27 * w, -0.5 * h + 0.61 * h  # cuts through panels of every grid
    xy = geometry.sample_xy_m
    held = (xy[:, 0] <= x1) & (xy[:, 1] <= y1)
    q = np.full(layout.n_panels, 0.05)
    state = np.zeros(geometry.state_size)
    for _ in range(400):  # 20 ms at 60 kPa: every lobe that may open is at its cap
        state = geometry.step(state, q, held, 60e3, 5e-5)
    covered_edge_m = (x1 + 0.5 * w) + (y1 + 0.5 * h)
    g = lobe_area_m2_per_m(np.array([0.05]), L)[0]
    # Each of the two cut segments may be off by half a sample spacing.
    assert geometry.volume_m3(state, q) == pytest.approx(g * covered_edge_m,
                                                          abs=g * EDGE_SAMPLE_SPACING_M)


def test_spill_off_leaves_the_lobes_shut():
    layout = BagLayout(rows=2, cols=2, strap_length_m=L)
    geometry = SpillGeometry.of(layout, 0.25, enabled=False)
    state = geometry.step(np.zeros(geometry.state_size), np.full(4, 0.05),
                          np.ones(geometry.n_samples, dtype=bool), 60e3, 5e-5)
    assert not state.any()


def test_the_replay_draws_each_open_lobe_as_a_box_of_its_volume_outside_the_footprint():
    from oopdrake.bag.spill_view import lobe_boxes, segment_edges

    geometry, state, q, _ = _geometry_and_state()
    layout = BagLayout(rows=4, cols=5, strap_length_m=L)
    centre, size, normal = lobe_boxes(segment_edges(layout), geometry, state, q)
    assert np.prod(size, axis=1).sum() == pytest.approx(geometry.volume_m3(state, q), rel=1e-9)
    # Inner face on the footprint's edge, the box beyond it, its base on the mount.
    half = np.array([layout.width_m, layout.height_m]) / 2
    inner = np.abs(((centre[:, :2] - 0.5 * size[:, :1] * normal) * normal).sum(axis=1))
    assert np.allclose(inner, (np.abs(normal) * half).sum(axis=1))
    assert np.allclose(centre[:, 2] - 0.5 * size[:, 2], 0.0)


# A rigid 0.4 m plate facing the wall's bag at 8 cm (as tests/test_airbag_deployment.py).
PLATE = ("directives=[{add_directives: {file: package://oopdrake/directives/"
         "free_deployment.dmd.yaml}}, {add_model: {name: plate, file: "
         "package://oopdrake/sdf/rigid_plate.sdf}}, {add_weld: {parent: world, "
         "child: plate::plate, X_PC: {translation: [0.08, 0, 0.9]}}}]")


def _monitored(overrides: list[str], obstacle: str) -> dict[str, np.ndarray]:
    """Run the free-deployment bag against an obstacle body, sampling each step: gauge
    pressure, the panels' axial force on the obstacle, its contact area and the panels
    touching it, and the lobes' contact area."""

    from oopdrake.simulate import (
        add_monitor,
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    scenario = load_scenario(FREE, overrides)
    built = build_diagram(scenario)
    plant = built.plant
    inspector = built.scene_graph.model_inspector()
    panels = {body.index() for body in built.bag.panel_bodies(plant)}
    target = plant.GetBodyByName(obstacle).index()
    simulator = new_simulator(built)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(root)
    gas, geometry = built.gas, built.diagram.GetSubsystemByName("bag_geometry")
    spill = built.diagram.GetSubsystemByName("side_wall_spill")
    log: dict[str, list] = {k: [] for k in ("gauge_pa", "force_n", "area_m2", "touching",
                                            "lobe_area_m2")}
    axis = np.array([1.0, 0.0, 0.0])  # the wall's bag deploys along world +x

    def body(geometry_id):
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).index()

    def monitor(context):
        results = plant.get_contact_results_output_port().Eval(plant_context)
        force, area, touching = 0.0, 0.0, set()
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            s = info.contact_surface()
            a, b = body(s.id_M()), body(s.id_N())
            if target in (a, b) and (a in panels or b in panels):
                sign = 1.0 if b == target else -1.0  # F_Ac_W acts on M's body
                force -= sign * (info.F_Ac_W().translational() @ axis)
                area += s.total_area()
                touching.add(a if a in panels else b)
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            a, b = info.bodyA_index(), info.bodyB_index()
            if target in (a, b) and (a in panels or b in panels):
                f = info.contact_force() @ axis  # on body B
                force += f if b == target else -f
                touching.add(a if a in panels else b)
        for lobe in spill.GetOutputPort("lobe_forces").Eval(spill.GetMyContextFromRoot(context)):
            if lobe.body_index == target:  # the lobes' push where they lie on the obstacle
                force += lobe.F_Bq_W.translational() @ axis
        gas_context = gas.GetMyContextFromRoot(context)
        pressure = gas.GetOutputPort("pressure_pa").Eval(gas_context)[0]
        log["gauge_pa"].append(pressure - AMBIENT_PRESSURE_PA)
        log["force_n"].append(force)
        log["area_m2"].append(area)
        log["touching"].append(len(touching))
        geometry_log = geometry.GetOutputPort("log").Eval(geometry.GetMyContextFromRoot(context))
        log["lobe_area_m2"].append(geometry_log[LOBE_AREA])

    add_monitor(simulator, monitor)
    simulator.Initialize()
    advance_folded_then_fired(simulator, plant, built.bag, scenario.airbag.fire_time_s,
                              scenario.duration_s)
    return {k: np.array(v) for k, v in log.items()}


def test_a_face_on_a_flat_plate_pushes_it_with_pressure_times_contact_area():
    """Every panel lies on the plate, straps slack, the face level (no net tension): the
    force on the plate (Drake's contact force on it plus the lobes' push at their feet) is
    Δp × (face + the lobes' flat parts). The lobes carry a third of it: a bag blocked short
    of its straps spreads sideways."""
    run = _monitored([PLATE, "duration_s=0.04"], "plate")
    face = 0.16 * 0.1194  # footprint, m²
    on_plate = run["touching"] == 130
    assert on_plate.sum() > 100
    peak = int(np.argmax(np.where(on_plate, run["gauge_pa"], 0.0)))
    expected = run["gauge_pa"][peak] * (face + run["lobe_area_m2"][peak])
    assert run["force_n"][peak] == pytest.approx(expected, rel=0.03)
    assert run["lobe_area_m2"][peak] > 0.5 * face


def test_a_face_on_a_ball_wraps_it_more_as_the_pressure_rises(soft_ball):
    """The face tension lets the panels round the ball follow its surface: with the weak
    inflator (A = 1.4, ~4 kPa) fewer panels reach the ball and the patch is smaller than with
    the nominal one (A = 5.2, ~54 kPa), which presses the panels deeper into its flesh."""
    low, high = (_monitored([soft_ball, "duration_s=0.03", f"airbag.mass_flow_scale={a}"],
                            "ball") for a in (1.4, 5.2))
    assert high["gauge_pa"].max() > 5.0 * low["gauge_pa"].max()
    assert high["area_m2"].max() > 1.5 * low["area_m2"].max()
    assert high["touching"].max() > low["touching"].max()


def _plate_moved_to(y_m: float):
    """The free-deployment bag 30 ms against the rigid plate moved to world y = ``y_m``
    (centre): the built diagram and the simulator at its end."""

    from oopdrake.simulate import (
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    shifted = PLATE.replace("[0.08, 0, 0.9]", f"[0.08, {y_m}, 0.9]")
    scenario = load_scenario(FREE, [shifted, "duration_s=0.03"])
    built = build_diagram(scenario)
    simulator = new_simulator(built)
    simulator.Initialize()
    advance_folded_then_fired(simulator, built.plant, built.bag, scenario.airbag.fire_time_s,
                              scenario.duration_s)
    return built, simulator


def test_a_plate_over_part_of_the_face_holds_the_edge_it_covers():
    """The rigid plate moved sideways so that its edge crosses the bag's face: the edge points
    it holds back (a ray along the deployment axis meets it within the strap length) are
    exactly those in front of it, found by Drake's signed-distance query on the plate."""
    edge_y_m = 0.0237  # world y of the plate's edge, between sample points
    built, simulator = _plate_moved_to(0.2 + edge_y_m)
    spill = built.diagram.GetSubsystemByName("side_wall_spill")
    root = simulator.get_context()
    state = spill.GetOutputPort("state").Eval(spill.GetMyContextFromRoot(root))
    geometry = built.bag.spill
    X_WM = built.plant.CalcRelativeTransform(built.plant.GetMyContextFromRoot(root),
                                             built.plant.world_frame(), built.bag.module_frame)
    xy = geometry.sample_xy_m
    y_W = X_WM.multiply(np.column_stack([xy, np.zeros(len(xy))]).T)[1]
    in_front = y_W > edge_y_m
    assert 0 < in_front.sum() < len(in_front)
    assert np.array_equal(geometry.held(state), in_front)
    phi, _ = geometry.split(state)
    assert np.all(phi <= geometry.cap(state)) and phi.max() > 0.0


def test_section_sized_lobes_load_the_panels_and_bodies_by_the_work_of_their_volume():
    """Lobes whose edge points have sections S_k(h) (oopdrake.bag.lobe_section; here any
    smooth function of the depth cap h = min(q, q*)): ∂V/∂S_k is the coefficient of each
    point's body loads, Δp·∂V/∂q the load on the edge panel (through h and, past q*, the
    lobe shutting), and dV/dt their sum with the openings', travels' and sections' rates
    (finite differences); with every section the free one, the plain stadium."""
    layout = BagLayout(rows=4, cols=5, strap_length_m=L)
    geometry = SpillGeometry.of(layout, 0.25)
    rng = np.random.default_rng(11)
    n, m = geometry.n, geometry.n_samples
    held = rng.random(m) < 0.7
    state = np.concatenate([rng.uniform(0.0, 1.0, n), rng.uniform(-50.0, 50.0, n),
                            np.ones(n), held.astype(float)])
    q = rng.uniform(0.2 * L, 0.95 * L, layout.n_panels)  # some past q* = 2L/π
    assert (q > 2 * L / math.pi).any()
    alpha, beta = rng.uniform(0.0, 0.01, m), rng.uniform(0.0, 0.1, m)
    body = rng.uniform(0.0, 0.005, m)  # the part of S the bodies set

    def section(q_m, extra=0.0):
        h = geometry.depth_cap_m(q_m)
        return np.concatenate([alpha + beta * h + body + extra, beta, np.zeros(m)])

    grad = geometry.volume_gradient_m2(state, q, section(q))
    dq_h = 1e-7
    for i in range(len(q)):
        dq = np.zeros_like(q)
        dq[i] = dq_h
        numeric = (geometry.volume_m3(state, q + dq, section(q + dq))
                   - geometry.volume_m3(state, q - dq, section(q - dq))) / (2 * dq_h)
        assert grad[i] == pytest.approx(numeric, abs=1e-9)
    coef = geometry.point_coefficients_m(state, q)
    for k in np.flatnonzero(held)[:10]:
        e = np.zeros(m)
        e[k] = 1e-6
        numeric = (geometry.volume_m3(state, q, section(q, e))
                   - geometry.volume_m3(state, q, section(q, -e))) / 2e-6
        assert coef[k] == pytest.approx(numeric, rel=1e-7, abs=1e-12)
    assert (coef[~held] == 0.0).all()
    v = rng.uniform(-5.0, 5.0, layout.n_panels)
    rate = rng.uniform(-0.3, 0.3, m)
    dt = 1e-8
    phi, phi_rate = geometry.split(state)
    rest = state[2 * n:]
    ahead = np.concatenate([phi + dt * phi_rate, phi_rate, rest])
    behind = np.concatenate([phi - dt * phi_rate, phi_rate, rest])
    numeric = (geometry.volume_m3(ahead, q + dt * v, section(q + dt * v, dt * rate))
               - geometry.volume_m3(behind, q - dt * v, section(q - dt * v, -dt * rate))
               ) / (2 * dt)
    assert geometry.dvdt_m3_per_s(state, q, v, section(q), rate) == pytest.approx(numeric,
                                                                                 rel=1e-6)
    free = geometry.free_section(q)
    assert geometry.volume_m3(state, q, free) == pytest.approx(geometry.volume_m3(state, q),
                                                               rel=1e-12)
    assert np.allclose(geometry.volume_gradient_m2(state, q, free),
                       geometry.volume_gradient_m2(state, q), rtol=1e-12, atol=1e-15)


def _plate_gap_m(built, spill, context) -> np.ndarray:
    """Distance from each edge point on the mount to the plate along the deployment axis, m
    (inf where the ray misses it), from the plate's box and pose in the scene graph."""
    from pydrake.geometry import Role

    from oopdrake.bag.raycast import box_entry

    plant, inspector = built.plant, built.scene_graph.model_inspector()
    (gid,) = inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(
        plant.GetBodyByName("plate").index()), Role.kProximity)
    box = inspector.GetShape(gid)
    X_WG = spill.GetInputPort("geometry_query").Eval(context).GetPoseInWorld(gid)
    R = X_WG.rotation().matrix()
    half = 0.5 * np.array([box.width(), box.depth(), box.height()])
    return box_entry((spill._starts_W - X_WG.translation()) @ R, R.T @ spill._axis, half, 0.0)


@pytest.mark.parametrize("gate_m", [0.01, 0.02])
def test_an_edge_point_is_held_once_the_obstacle_comes_within_the_gate(gate_m):
    """The hold gate W (``airbag.spill_hold_gate_m``): with the face edge at depth q before the
    plate, which stands a gap d from the mount in front of every edge point, no point is held
    while d − q > W, and every one is once d − q < W."""
    from oopdrake.simulate import build_diagram

    built = build_diagram(load_scenario(FREE, [PLATE, f"airbag.spill_hold_gate_m={gate_m}"]))
    spill = built.diagram.GetSubsystemByName("side_wall_spill")
    context = spill.GetMyContextFromRoot(built.diagram.CreateDefaultContext())
    gap = _plate_gap_m(built, spill, context)
    d = float(gap.min())
    assert np.isfinite(gap).all() and np.allclose(gap, d) and 2 * gate_m < d < L
    n, free = built.bag.layout.n_panels, np.zeros(spill.geometry.n_samples, dtype=bool)
    assert not spill.held_now(context, np.full(n, d - 1.1 * gate_m), free).any()
    assert spill.held_now(context, np.full(n, d - 0.9 * gate_m), free).all()
    # Once held, a point is not tested again (it stays held: the state keeps it).
    assert not spill.held_now(context, np.full(n, d - 0.9 * gate_m), ~free).any()


def test_a_lobe_past_the_plate_edge_rises_beyond_it_and_pushes_the_plate_flank():
    """The plate moved sideways so that its +y edge stands 1 cm beyond the footprint's. Under
    the plate every lobe lies on it at the gap d: the lobes push it along the axis with the
    gauge pressure times their flat parts on it. The lobes off the +y edge run past its edge
    (e = 1 cm) and rise to the depth their face edge allows, h: their rims stand beyond it
    at L/2 − πh/4, or lodge against its edge with a rim 4/π·(L/2 − e) thick, and the lobe's
    gas there pushes the plate's flank back across the axis by the step in thickness (the
    closed forms of tests/test_lobe_section.py, with d and h from the plate's pose and the
    panels)."""
    y_c = -0.11  # plate centre, world y: its +y edge 1 cm beyond the footprint's (y = 0.08)
    built, simulator = _plate_moved_to(y_c)
    spill = built.diagram.GetSubsystemByName("side_wall_spill")
    context = spill.GetMyContextFromRoot(simulator.get_context())
    g = spill.geometry
    x = context.get_discrete_state(0).get_value()
    q = spill.GetInputPort("panel_state").Eval(context)[: g.n_panels]
    gauge = spill.GetInputPort("pressure_pa").Eval(context)[0] - AMBIENT_PRESSURE_PA
    assert gauge > 1e3
    coef = g.point_coefficients_m(x, q)
    m = g.n_samples
    section = spill.GetOutputPort("section").Eval(context)
    contact = section[2 * m:]
    plate = built.plant.GetBodyByName("plate").index()
    (push,) = [f for f in spill.GetOutputPort("lobe_forces").Eval(context)
               if f.body_index == plate]
    force = push.F_Bq_W.translational()
    axis = spill._axis
    assert force @ axis == pytest.approx(gauge * float(coef @ contact), rel=1e-9)
    # The flanks: the +y lobes, d and h from the plate and the panels, e = 1 cm.
    d = _plate_gap_m(built, spill, context)
    h = g.depth_cap_m(q)
    normal_W = spill._normals_W
    on_edge = (normal_W[:, 1] > 0.5) & g.held(x) & (d < h)
    assert on_edge.sum() > 10
    half, e = 0.5 * g.strap_length_m, 0.01
    f_d, f_h = half - 0.25 * math.pi * d, half - 0.25 * math.pi * h
    rim = 4 / math.pi * (half - e)
    step = np.where(e >= f_d, 0.0, np.where(e < f_h, h - d, rim - d))
    assert (step[on_edge] > 0.0).any()
    expected_y = -gauge * float(coef[on_edge] @ step[on_edge])
    assert force[1] == pytest.approx(expected_y, rel=2e-3)
    assert force[1] < 0.0 and abs(force[2]) < 1e-6 * abs(force[1])


def test_side_walls_higher_than_the_straps_keep_their_fabric_at_the_strap():
    """With walls one strap high (the default) a lobe is drawn shut as its edge reaches the
    strap (g(L) = 0, ∂V/∂q < 0 past q* = 2L/π); with walls W higher than the straps the edge
    at its strap still has W − q of slack: the stadium g = q·W/2 − πq²/8, ∂V/∂q = l·(W/2 −
    πq/4) > 0, and W/L times the moving fabric."""
    strap, wall = 0.14, 0.50
    layout = BagLayout(rows=3, cols=4, strap_length_m=strap)
    one_high = SpillGeometry.of(layout, 0.25)
    tall = SpillGeometry.of(layout, 0.25, side_wall_m=wall)
    assert one_high.wall_m == strap and tall.wall_m == wall
    assert tall.q_star_m == pytest.approx(2.0 * wall / math.pi)
    state = np.concatenate([np.ones(one_high.n), np.zeros(one_high.n)])  # every lobe open
    edge = one_high.edge_m.sum()
    at_strap = np.full(layout.n_panels, strap)
    assert one_high.volume_m3(state, at_strap) == pytest.approx(0.0, abs=1e-15)
    assert tall.volume_m3(state, at_strap) == pytest.approx(
        edge * (strap * wall / 2.0 - math.pi * strap ** 2 / 8.0), rel=1e-12)
    q = np.full(layout.n_panels, 0.12)  # past q* of the one-high wall (89 mm), below the strap
    assert one_high.volume_gradient_m2(state, q).sum() < 0.0
    assert tall.volume_gradient_m2(state, q).sum() == pytest.approx(
        edge * (wall / 2.0 - math.pi * 0.12 / 4.0), rel=1e-12)
    assert np.allclose(tall.mass_kg, one_high.mass_kg * wall / strap, rtol=1e-12)
    with pytest.raises(UserError, match="side_wall_m"):
        SpillGeometry.of(layout, 0.25, side_wall_m=0.10)


# PLATE, but the plate a free body (at the same pose by default), so that it can be moved.
FREE_PLATE = ("directives=[{add_directives: {file: package://oopdrake/directives/"
              "free_deployment.dmd.yaml}}, {add_model: {name: plate, file: "
              "package://oopdrake/sdf/rigid_plate.sdf, default_free_body_pose: "
              "{plate: {translation: [0.08, 0, 0.9]}}}}]")


def _bag_at(built, root, q_m: float, phi: float = 0.5, held: np.ndarray | None = None,
            panel_rate_mps: float = 0.0, plate_x_m: float | None = None,
            closing_mps: float = 0.0):
    """Set the free-deployment diagram's context ``root``: every panel at ``q_m`` moving out
    at ``panel_rate_mps``, each lobe open ``phi`` (cap 1) with the ``held`` edge points (all
    by default) and, with FREE_PLATE, the plate's face ``plate_x_m`` out from the wall,
    closing on it at ``closing_mps``. Returns the spill system and its context."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.math import SpatialVelocity

    plant = built.plant
    plant_context = plant.GetMyMutableContextFromRoot(root)
    for joint in built.bag.joints:
        joint.set_translation(plant_context, q_m)
        joint.set_translation_rate(plant_context, panel_rate_mps)
    if plate_x_m is not None:
        plate = plant.GetBodyByName("plate")
        plant.SetFreeBodyPose(plant_context, plate, RigidTransform([plate_x_m, 0.0, 0.9]))
        plant.SetFreeBodySpatialVelocity(plant_context, plate, SpatialVelocity(
            np.zeros(3), np.array([-closing_mps, 0.0, 0.0])))
    spill = built.diagram.GetSubsystemByName("side_wall_spill")
    context = spill.GetMyMutableContextFromRoot(root)
    g = spill.geometry
    held = np.ones(g.n_samples, dtype=bool) if held is None else held
    context.SetDiscreteState(np.concatenate([np.full(g.n, phi), np.zeros(g.n), np.ones(g.n),
                                             held.astype(float)]))
    return spill, context


def test_the_spill_reuses_its_lobe_sections_only_while_their_inputs_are_unchanged(monkeypatch):
    """The sections are kept with the held points and the plant state they came from: a
    change of the lobes' opening alone reuses them (no new kernel call, same bits); a change
    of the panels' travel, of the held points or of the obstacle's pose alone computes them
    again, bit-for-bit what a fresh system gives for the same state."""
    import oopdrake.bag.spill as spill_module
    from oopdrake.simulate import build_diagram

    calls = []
    kernel = spill_module.sections

    def counted(*args, **kwargs):
        calls.append(1)
        return kernel(*args, **kwargs)

    monkeypatch.setattr(spill_module, "sections", counted)
    scenario = load_scenario(FREE, [FREE_PLATE])

    def section_of(built, root, q_m: float, phi: float, held: np.ndarray,
                   plate_x_m: float = 0.08) -> np.ndarray:
        """The spill's section output with every panel at ``q_m``, the given lobe state and
        the plate's face ``plate_x_m`` out from the wall."""
        spill, context = _bag_at(built, root, q_m, phi, held, plate_x_m=plate_x_m)
        return spill.GetOutputPort("section").Eval(context).copy()

    built = build_diagram(scenario)
    root = built.diagram.CreateDefaultContext()
    m = built.bag.spill.n_samples
    every = np.ones(m, dtype=bool)
    first = section_of(built, root, 0.03, 0.5, every)
    assert len(calls) == 1
    assert np.array_equal(section_of(built, root, 0.03, 0.8, every), first)
    assert len(calls) == 1
    before = first
    # At 7.5 cm of travel the plate 8 cm out is clear of the lobes (their depth cap is
    # nearer); at 7 cm it is above them.
    for q_m, held, plate_x_m in ((0.075, every, 0.08), (0.075, every, 0.07),
                                 (0.075, np.arange(m) % 3 == 0, 0.07)):
        again = section_of(built, root, q_m, 0.8, held, plate_x_m)
        other = build_diagram(scenario)
        fresh = section_of(other, other.diagram.CreateDefaultContext(), q_m, 0.8, held,
                           plate_x_m)
        assert np.array_equal(again, fresh) and not np.array_equal(again, before)
        before = again
    assert len(calls) == 1 + 2 * 3


def test_the_spill_reuses_its_section_rate_only_while_the_plant_state_is_unchanged(
        monkeypatch):
    """The lobes' section rate is kept with the plant state it came from: asked again on the
    same state it is not computed again; the plate closing on the lobes twice as fast gives
    twice the (negative) rate, as a fresh system does."""
    from oopdrake.bag.spill import SideWallSpill
    from oopdrake.simulate import build_diagram

    calls = []
    velocities = SideWallSpill._load_velocities

    def counted(self, *args):
        calls.append(1)
        return velocities(self, *args)

    monkeypatch.setattr(SideWallSpill, "_load_velocities", counted)
    scenario = load_scenario(FREE, [FREE_PLATE])

    def rate_of(built, root, closing_mps: float) -> np.ndarray:
        """The section rate with every panel at 7.5 cm, every point held, and the plate at
        7 cm moving towards the wall at ``closing_mps``."""
        spill, context = _bag_at(built, root, 0.075, plate_x_m=0.07, closing_mps=closing_mps)
        return spill.GetOutputPort("section_rate_m2_per_s").Eval(context).copy()

    built = build_diagram(scenario)
    root = built.diagram.CreateDefaultContext()
    slow = rate_of(built, root, 1.0)
    assert len(calls) == 1 and (slow < 0.0).any()
    assert np.array_equal(rate_of(built, root, 1.0), slow) and len(calls) == 1
    fast = rate_of(built, root, 2.0)
    assert len(calls) == 2
    assert np.allclose(fast, 2.0 * slow, rtol=1e-12, atol=0.0)
    other = build_diagram(scenario)
    assert np.array_equal(rate_of(other, other.diagram.CreateDefaultContext(), 2.0), fast)


def test_the_bag_geometry_reuses_its_volume_only_while_its_inputs_are_unchanged(monkeypatch):
    """The bag's volume and its rate are kept with the inputs they came from: the same panel
    state written again (a new cache ticket, the same bits) reuses them without computing
    the lobes again; another travel computes them again, bit-for-bit what a fresh system
    gives for that state."""
    from oopdrake.bag.spill import SpillGeometry
    from oopdrake.simulate import build_diagram

    calls = {"volume": 0, "rate": 0}
    volume, rate = SpillGeometry.volume_m3, SpillGeometry.dvdt_m3_per_s

    def counted_volume(self, *args, **kwargs):
        calls["volume"] += 1
        return volume(self, *args, **kwargs)

    def counted_rate(self, *args, **kwargs):
        calls["rate"] += 1
        return rate(self, *args, **kwargs)

    monkeypatch.setattr(SpillGeometry, "volume_m3", counted_volume)
    monkeypatch.setattr(SpillGeometry, "dvdt_m3_per_s", counted_rate)
    scenario = load_scenario(FREE, [PLATE])

    def geometry_at(built, root, q_m: float) -> tuple[float, float]:
        """Volume and rate with every panel at ``q_m`` moving out at 3 m/s, lobes open."""
        _bag_at(built, root, q_m, panel_rate_mps=3.0)
        geometry = built.diagram.GetSubsystemByName("bag_geometry")
        context = geometry.GetMyContextFromRoot(root)
        return (geometry.GetOutputPort("volume_m3").Eval(context)[0],
                geometry.GetOutputPort("dvdt_m3_per_s").Eval(context)[0])

    built = build_diagram(scenario)
    root = built.diagram.CreateDefaultContext()
    first = geometry_at(built, root, 0.05)
    assert calls == {"volume": 1, "rate": 1}
    assert geometry_at(built, root, 0.05) == first
    assert calls == {"volume": 1, "rate": 1}
    again = geometry_at(built, root, 0.07)
    assert calls == {"volume": 2, "rate": 2}
    other = build_diagram(scenario)
    assert again == geometry_at(other, other.diagram.CreateDefaultContext(), 0.07)
    assert again != first
