"""Build the Drake diagram of a scenario and run it: plant, bag, gas, loggers, visualisation.

``run_scenario`` reads top to bottom, one comment per stage (hardware_sim style): plant, fixture
directives, bag, finalize, gas and membrane systems, logging, visualisation, simulate, collect.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from oopdrake.bag.layout import FULL_VOLUME_FRACTION, BagLayout
from oopdrake.bag.membrane import (
    BagGeometry,
    BagHandles,
    MembraneLoad,
    MembraneProperties,
    PanelContact,
    add_bag,
)
from oopdrake.bag.occupant_load import BagLoadOnOccupant, load_metrics
from oopdrake.bag.spill import SideWallSpill
from oopdrake.bag.spill_view import LobeView
from oopdrake.dummies import PACKAGE_XML
from oopdrake.errors import UserError
from oopdrake.gas import thermo
from oopdrake.gas.airbag import LOG_CHANNELS as GAS_CHANNELS
from oopdrake.gas.airbag import AirbagGas
from oopdrake.gas.inflator import INFLATOR_TEMPERATURE_K, MassFlowCurve, reference_curve
from oopdrake.gas.model import I_MIN, GasParameters, Vent
from oopdrake.occupant import (
    Occupant,
    add_occupant,
    add_occupant_sensors,
    injury_metrics,
    sensor_channels,
)
from oopdrake.scenario import AirbagConfig, Pose, Scenario, scenario_parameters


def pose_to_transform(pose: Pose) -> RigidTransform:
    """A scenario Pose as a RigidTransform."""
    return RigidTransform(RollPitchYaw(np.radians(pose.rpy_deg)), np.asarray(pose.xyz_m, float))


def inflow_curve(scenario: Scenario) -> MassFlowCurve:
    """The inflator mass flow of the scenario: reference × A, shifted to the fire time."""
    curve = reference_curve().scaled(scenario.airbag.mass_flow_scale)
    return MassFlowCurve(np.asarray(curve.times_s) + scenario.airbag.fire_time_s,
                         np.asarray(curve.mdot_kg_per_s))


def gas_parameters(scenario: Scenario) -> GasParameters:
    """Gas-model parameters of a scenario (inflator of docs/study.md §2, air in the folded bag)."""
    bag = scenario.airbag
    return GasParameters(
        inflow=inflow_curve(scenario),
        inflator_gas=thermo.INFLATOR_GAS,
        inflator_temperature_k=INFLATOR_TEMPERATURE_K,
        initial_gas=thermo.AIR,
        fabric_permeability=bag.fabric_permeability,
        vents=tuple(Vent(v.area_m2, v.discharge_coefficient) for v in bag.vents),
        heat_transfer_coefficient_w_per_m2k=bag.heat_transfer_coefficient_w_per_m2k,
    )


def bag_layout(scenario: Scenario) -> BagLayout:
    """Panel layout of a scenario's bag."""
    bag = scenario.airbag
    return BagLayout(rows=bag.panel_rows, cols=bag.panel_cols, width_m=bag.footprint_width_m,
                     height_m=bag.footprint_height_m, strap_length_m=bag.strap_length_m,
                     initial_depth_m=bag.initial_depth_m,
                     min_depth_m=min(0.002, bag.initial_depth_m))


@dataclass
class Built:
    """A built diagram and the handles to read it."""

    diagram: object
    plant: object
    scene_graph: object
    bag: BagHandles
    gas: AirbagGas
    loggers: dict[str, tuple[VectorLogSink, tuple[str, ...]]]
    visualizer: object | None = None
    occupant: Occupant | None = None


@dataclass
class RunResult:
    """Channels (SI, one row per logged plant step), metrics and run status."""

    status: str
    reason: str
    channels: pd.DataFrame
    metrics: dict[str, float] = field(default_factory=dict)


@dataclass
class Models:
    """The finalized plant of a scenario: fixture, bag panels and occupant."""

    plant: object
    scene_graph: object
    bag: BagHandles
    mount: object
    occupant: Occupant | None


def add_models(builder: DiagramBuilder, scenario: Scenario) -> Models:
    """Add the plant with the fixture, the bag panels and the occupant, and finalize it."""
    # Plant: discrete, hydroelastic contact.
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=scenario.time_step_s,
                             discrete_contact_approximation=scenario.discrete_contact_approximation,
                             contact_model="hydroelastic_with_fallback"),
        builder)
    # Fixture and interior from model directives.
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    except RuntimeError as e:
        raise UserError(f"directives: {str(e).splitlines()[0]}") from e
    # Bag panels under the module frame.
    mount = _frame(plant, scenario.airbag.mount_frame)
    bag = add_bag(plant, scene_graph, bag_layout(scenario), mount,
                  pose_to_transform(scenario.airbag.module_pose),
                  MembraneProperties(face_tension_radius_m=scenario.airbag.face_tension_radius_m,
                                     side_wall_spill=scenario.airbag.spill == "side_walls",
                                     spill_edge_spacing_m=scenario.airbag.spill_edge_spacing_m),
                  PanelContact(hydroelastic_modulus_pa=scenario.airbag.panel_hydroelastic_modulus_pa,
                               rigid=scenario.airbag.panel_contact == "rigid"))
    # The occupant, at its pose, free under gravity.
    occupant = add_occupant(plant, parser, scenario) if scenario.dummy else None
    plant.Finalize()
    if not plant.IsAnchored(mount.body()):
        raise UserError(f"airbag.mount_frame {scenario.airbag.mount_frame!r} must be fixed "
                        "to the world")
    return Models(plant, scene_graph, bag, mount, occupant)


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None,
                  publish_period_s: float | None = None) -> Built:
    """Assemble plant, fixture, bag, gas, membrane load and loggers for one scenario."""
    builder = DiagramBuilder()
    models = add_models(builder, scenario)
    plant, scene_graph, bag, occupant = (models.plant, models.scene_graph, models.bag,
                                         models.occupant)
    layout = bag.layout
    if occupant is not None:
        add_occupant_sensors(builder, plant, occupant)
    # Gas, geometry and membrane load systems.
    X_WM = plant.CalcRelativeTransform(plant.CreateDefaultContext(), plant.world_frame(),
                                       bag.module_frame)
    gas = builder.AddNamedSystem("airbag_gas", AirbagGas(
        gas_parameters(scenario), layout.volume_m3(np.full(layout.n_panels,
                                                            layout.initial_depth_m)),
        scenario.time_step_s))
    geometry = builder.AddNamedSystem("bag_geometry", BagGeometry(bag))
    load = builder.AddNamedSystem("membrane_load", MembraneLoad(
        plant, bag, gas.model.p.ambient_pressure_pa, X_WM.rotation().col(2)))
    mount_ids = plant.GetCollisionGeometriesForBody(models.mount.body())
    spill = builder.AddNamedSystem("side_wall_spill", SideWallSpill(
        bag.spill, X_WM, [*bag.geometry_ids, *mount_ids], gas.model.p.ambient_pressure_pa,
        scenario.time_step_s))
    builder.Connect(scene_graph.get_query_output_port(), spill.GetInputPort("geometry_query"))
    panel_state = plant.get_state_output_port(bag.model_instance)
    builder.Connect(panel_state, geometry.GetInputPort("panel_state"))
    builder.Connect(panel_state, spill.GetInputPort("panel_state"))
    builder.Connect(gas.GetOutputPort("pressure_pa"), spill.GetInputPort("pressure_pa"))
    builder.Connect(geometry.GetOutputPort("blocked_per_panel_m2"),
                    spill.GetInputPort("blocked_per_panel_m2"))
    for target in (geometry, load):
        builder.Connect(spill.GetOutputPort("state"), target.GetInputPort("spill_state"))
    builder.Connect(plant.get_contact_results_output_port(),
                    geometry.GetInputPort("contact_results"))
    for name in ("volume_m3", "dvdt_m3_per_s", "leak_area_m2"):
        builder.Connect(geometry.GetOutputPort(name), gas.GetInputPort(name))
    builder.Connect(gas.GetOutputPort("pressure_pa"), load.GetInputPort("pressure_pa"))
    builder.Connect(panel_state, load.GetInputPort("panel_state"))
    builder.Connect(load.GetOutputPort("spatial_forces"),
                    plant.get_applied_spatial_force_input_port())
    # The bag's force on each body region of the occupant.
    occupant_load = None
    if occupant is not None:
        occupant_load = builder.AddNamedSystem("bag_load_on_occupant", BagLoadOnOccupant(
            plant, bag, occupant.instance, X_WM.rotation().col(2)))
        builder.Connect(plant.get_contact_results_output_port(),
                        occupant_load.GetInputPort("contact_results"))
    # Loggers, one sample per plant step.
    loggers: dict[str, tuple[VectorLogSink, tuple[str, ...]]] = {}
    panel_names = tuple(f"panel_{i}_travel_m" for i in range(layout.n_panels)) + tuple(
        f"panel_{i}_velocity_mps" for i in range(layout.n_panels))
    blocked_names = tuple(f"panel_{i}_blocked_m2" for i in range(layout.n_panels))
    for key, port, names in (
        ("gas", gas.GetOutputPort("log"), GAS_CHANNELS),
        ("geometry", geometry.GetOutputPort("log"), BagGeometry.LOG_CHANNELS),
        ("panels", panel_state, panel_names),
        ("blocked", geometry.GetOutputPort("blocked_per_panel_m2"), blocked_names),
        *((("occupant_load", occupant_load.GetOutputPort("loads_n"),
            BagLoadOnOccupant.CHANNELS),) if occupant_load is not None else ()),
    ):
        sink = builder.AddNamedSystem(f"log_{key}", VectorLogSink(port.size(),
                                                                   scenario.time_step_s))
        builder.Connect(port, sink.get_input_port())
        loggers[key] = (sink, names)
    # Visualisation.
    visualizer = None
    if meshcat is not None:
        params = MeshcatVisualizerParams(role=Role.kIllustration,
                                         publish_period=publish_period_s or 1 / 64)
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
        lobes = builder.AddNamedSystem("lobe_view", LobeView(
            meshcat, layout, bag.spill, X_WM, publish_period_s or 1 / 64))
        builder.Connect(panel_state, lobes.GetInputPort("panel_state"))
        builder.Connect(spill.GetOutputPort("state"), lobes.GetInputPort("spill_state"))
        # Look at the middle of the inflated bag from the front-left, slightly above.
        target = X_WM.translation() + 0.5 * layout.strap_length_m * X_WM.rotation().col(2)
        meshcat.SetCameraPose(target + np.array([0.9, -0.9, 0.45]), target)
    diagram = builder.Build()
    return Built(diagram, plant, scene_graph, bag, gas, loggers, visualizer, occupant)


def _frame(plant, name: str):
    """Look up ``world`` or ``model::frame`` in the plant."""
    if name == "world":
        return plant.world_frame()
    if "::" not in name:
        raise UserError(f"airbag.mount_frame {name!r}: expected 'world' or 'model::frame'")
    model, frame = name.split("::", 1)
    if not plant.HasModelInstanceNamed(model):
        raise UserError(f"airbag.mount_frame {name!r}: no model instance {model!r}")
    instance = plant.GetModelInstanceByName(model)
    if not plant.HasFrameNamed(frame, instance):
        raise UserError(f"airbag.mount_frame {name!r}: model {model!r} has no frame {frame!r}")
    return plant.GetFrameByName(frame, instance)


def collect_channels(built: Built, context) -> pd.DataFrame:
    """All logged channels as one table indexed by time (SI units)."""
    columns: dict[str, np.ndarray] = {}
    times = None
    for sink, names in built.loggers.values():
        log = sink.FindLog(context)
        if times is None:
            times = log.sample_times()
            columns["time_s"] = times
        data = log.data()
        n = min(data.shape[1], len(times))
        for i, name in enumerate(names):
            columns[name] = data[i, :n]
    if built.occupant is not None:
        sensor = sensor_channels(built.occupant, context)
        for name in sensor.columns:
            columns[name] = sensor[name].to_numpy()[: len(times)]
    return pd.DataFrame(columns)


def bag_metrics(built: Built, channels: pd.DataFrame, gas_state_0: np.ndarray,
                gas_state: np.ndarray, fire_time_s: float) -> dict[str, float]:
    """Bag metrics: peak pressure, deployment times (from firing), balances.

    ``bag_time_to_full_s``: first time the volume reaches 95 % of the full (straps taut)
    volume, NaN if it never does (an occupant in the way). ``bag_time_to_deployed_s``: first
    time the volume reaches 95 % of the largest volume of the run (the end of the deployment,
    also when obstructed: then it includes the time the bag spends pushing the occupant away).
    ``bag_time_to_unfolded_s``: first time every panel is unfolded (at 95 % of its strap
    length, or stopped by contact). ``bag_time_in_place_s``: first time 95 % of the panels have
    been out (95 % of their strap length) or on something (see :func:`in_place_fraction`),
    NaN if the bag never gets there; ``bag_in_place_fraction_35ms``: the share of panels in
    place ``IN_PLACE_BY_S`` after firing; ``bag_volume_fraction_35ms``: the bag's volume then
    over its full volume (a continuous measure of how far out a free bag is, which a response
    surface can fit where the in-place share jumps from 0 to 1). All are measured from the
    fire time; the two at 35 ms are NaN for a run that ends sooner.
    ``bag_face_tension_capped_s``: time for which the face's Laplace tension was held at the
    plant step's stability cap (0 when the step resolves the tension throughout).
    """
    layout = built.bag.layout
    full = layout.full_volume_m3
    t = channels["time_s"].to_numpy()
    v = channels["bag_volume_m3"].to_numpy()
    p = channels["bag_pressure_pa"].to_numpy()
    reached = np.nonzero(v >= FULL_VOLUME_FRACTION * full)[0]
    deployed = np.nonzero(v >= FULL_VOLUME_FRACTION * np.max(v))[0]
    unfolded = np.nonzero(channels["bag_unfolded_fraction"].to_numpy() >= 1.0)[0]
    in_place = in_place_fraction(channels, layout, fire_time_s)
    placed = np.nonzero(in_place >= FULL_VOLUME_FRACTION)[0]
    by = np.nonzero(t - fire_time_s <= IN_PLACE_BY_S + 1e-12)[0]
    long_enough = t[-1] - fire_time_s >= IN_PLACE_BY_S - 1e-12
    model = built.gas.model
    return {
        "bag_peak_pressure_pa": float(np.max(p)),
        "bag_peak_pressure_time_s": float(t[int(np.argmax(p))] - fire_time_s),
        "bag_time_to_full_s": float(t[reached[0]] - fire_time_s) if reached.size else math.nan,
        "bag_time_to_deployed_s": float(t[deployed[0]] - fire_time_s),
        "bag_time_to_unfolded_s": (float(t[unfolded[0]] - fire_time_s) if unfolded.size
                                   else math.nan),
        "bag_time_in_place_s": (float(t[placed[0]] - fire_time_s) if placed.size
                                else math.nan),
        "bag_in_place_fraction_35ms": float(in_place[by[-1]]) if long_enough else math.nan,
        "bag_volume_fraction_35ms": float(v[by[-1]] / full) if long_enough else math.nan,
        "bag_face_tension_capped_s": _tension_capped_s(built, t, p),
        "bag_full_volume_m3": float(full),
        "bag_peak_volume_m3": float(np.max(v)),
        "bag_peak_spill_volume_m3": float(channels["bag_spill_volume_m3"].max()),
        "bag_max_blocked_area_m2": float(channels["bag_blocked_area_m2"].max()),
        "bag_inflator_mass_kg": float(gas_state[I_MIN] - gas_state_0[I_MIN]),
        "bag_mass_balance_rel_error": float(model.mass_balance_error(gas_state_0, gas_state)),
        "bag_energy_balance_rel_error": float(model.energy_balance_error(gas_state_0, gas_state)),
    }


#: The study's latest full deployment in the vehicle, s after firing (STUDY.md §3: 20–35 ms).
IN_PLACE_BY_S = 0.035


def in_place_fraction(channels: pd.DataFrame, layout: BagLayout,
                      fire_time_s: float) -> np.ndarray:
    """Share of panels in place at each sample (0 … 1, never falling).

    A panel is in place once, since firing, it has reached 95 % of its strap length (out) or
    touched something (on the occupant, the seat, the door): a bag in place has nothing left
    to unfold. Unlike the volume-based deployment time, a weak bag that stalls part-way out
    never gets there. A bag counts as in place at 95 % of its panels (as it counts as full at
    95 % of its volume): a panel between two contacts, held back by the face's tension, may
    never be out or touching (the nominal Heidelberg bag: one edge panel of 130 stays at 77 %
    of its strap beside the chest).
    """
    n = layout.n_panels
    q = channels[[f"panel_{i}_travel_m" for i in range(n)]].to_numpy()
    blocked = channels[[f"panel_{i}_blocked_m2" for i in range(n)]].to_numpy()
    fired = (channels["time_s"].to_numpy() >= fire_time_s)[:, None]
    placed = fired & ((q >= BagGeometry.UNFOLDED_TRAVEL_FRACTION * layout.strap_length_m)
                      | (blocked > 0.0))
    return np.mean(np.logical_or.accumulate(placed, axis=0), axis=1)


def _tension_capped_s(built: Built, t_s: np.ndarray, p_pa: np.ndarray) -> float:
    """Time, s, for which the face tension of the pressure log exceeded the stability cap."""
    if len(t_s) < 2:
        return 0.0
    load = built.diagram.GetSubsystemByName("membrane_load")
    capped = load.face_tension_n_per_m(p_pa) > load.max_face_tension_n_per_m
    return float(np.sum(np.diff(t_s)[capped[1:]]))


def advance_folded_to_fire(simulator: Simulator, plant, bag: BagHandles,
                           fire_time_s: float, duration_s: float) -> float:
    """Advance to the fire time (clamped to [0, ``duration_s``]) with the bag's panels locked
    at their folded depth, then unlock them; returns that fire time.

    A folded bag sits in its module behind the cover until the inflator fires: nothing moves
    it while the occupant settles. Left free, the panels and the trapped air form a gas spring
    whose one-sided fabric leak rectifies round-off (a 3e-11 Pa start above ambient was
    enough): the pack breathed out and collapsed to its minimum depth on some grids and not
    on others, so the deployment started from a different bag. The updates due at the fire
    time are left to the next AdvanceTo (any AdvanceTo, even to the same time, takes them).
    """
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    fire = min(max(fire_time_s, 0.0), duration_s)
    if fire > simulator.get_context().get_time():
        for joint in bag.joints:
            joint.Lock(context)
        simulator.AdvanceTo(fire)
        for joint in bag.joints:
            joint.Unlock(context)
    return fire


def advance_folded_then_fired(simulator: Simulator, plant, bag: BagHandles,
                              fire_time_s: float, duration_s: float) -> None:
    """Advance to ``duration_s``, the bag folded until ``fire_time_s``
    (:func:`advance_folded_to_fire`)."""
    advance_folded_to_fire(simulator, plant, bag, fire_time_s, duration_s)
    simulator.AdvanceTo(duration_s)


#: Scenario fields that act only once the inflator fires (airbag.<name>): design points that
#: differ only in these share one settle (tests/test_settle.py shows the branch is exact).
FIRED_ONLY_FIELDS = ("mass_flow_scale", "strap_length_m", "fabric_permeability")


def settle_key(scenario: Scenario) -> str:
    """What the occupant's settle before firing depends on: the scenario without the fields
    that act only from the fire time on."""
    airbag = dataclasses.replace(scenario.airbag,
                                 **{f: getattr(AirbagConfig(), f) for f in FIRED_ONLY_FIELDS})
    return json.dumps(scenario_parameters(dataclasses.replace(scenario, airbag=airbag)),
                      sort_keys=True, default=str)


@dataclass
class Settled:
    """A run stopped at its fire time: the diagram's state then, and its channels before."""

    context: Context
    channels: pd.DataFrame


#: Settled states of this process, by settle_key (a batch worker meets each configuration of
#: its design again and again; a few are kept).
_SETTLED: OrderedDict[str, Settled] = OrderedDict()
_SETTLED_KEEP = 4


def settled(scenario: Scenario) -> Settled:
    """The scenario settled to its fire time with the bag folded, once per process and key."""
    key = settle_key(scenario)
    if key in _SETTLED:
        _SETTLED.move_to_end(key)
        return _SETTLED[key]
    built = build_diagram(scenario)
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    # Stop at the fire time: the branched run takes the updates due then at its first step,
    # as the full run does.
    fire = advance_folded_to_fire(simulator, built.plant, built.bag,
                                  scenario.airbag.fire_time_s, scenario.duration_s)
    context = simulator.get_context()
    channels = collect_channels(built, context)
    result = Settled(context.Clone(), channels[channels["time_s"] < fire].copy())
    _SETTLED[key] = result
    while len(_SETTLED) > _SETTLED_KEEP:
        _SETTLED.popitem(last=False)
    return result


def _start_from(context: Context, start: Settled) -> None:
    """Put a fresh context of a same-structure diagram into the settled state (state only:
    parameters, such as the folded bag's joint locks, stay the fresh context's)."""
    context.SetTime(start.context.get_time())
    source = start.context
    if source.num_continuous_states():
        context.get_mutable_continuous_state().SetFrom(source.get_continuous_state())
    if source.num_discrete_state_groups():
        context.get_mutable_discrete_state().SetFrom(source.get_discrete_state())
    if source.num_abstract_states():
        context.get_mutable_abstract_state().SetFrom(source.get_abstract_state())


def run_scenario(scenario: Scenario, meshcat: Meshcat | None = None,
                 realtime_rate: float = 0.0, publish_period_s: float | None = None,
                 share_settle: bool = False) -> RunResult:
    """Simulate one scenario; a solver failure gives status 'failed' with its reason.

    ``share_settle``: start at the fire time from this process's settle of the same
    configuration (:func:`settled`; the first run of a configuration settles it). The metrics
    and channels are those of the full run. Ignored with a live view (it shows the settle).
    """
    wall_start = time.perf_counter()
    fire = min(max(scenario.airbag.fire_time_s, 0.0), scenario.duration_s)
    start = None
    if share_settle and meshcat is None and fire > 0.0:
        try:
            start = settled(scenario)
        except (RuntimeError, ArithmeticError):
            start = None  # the full run below meets the failure and reports it
    built = build_diagram(scenario, meshcat, publish_period_s)
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    gas_context = built.gas.GetMyContextFromRoot(context)
    x0 = built.gas.get_state(gas_context)
    status, reason = "ok", ""
    try:
        if start is not None:
            _start_from(context, start)
        simulator.Initialize()
        advance_folded_then_fired(simulator, built.plant, built.bag,
                                  scenario.airbag.fire_time_s, scenario.duration_s)
    except (RuntimeError, ArithmeticError) as e:
        status, reason = "failed", f"simulation failed at t = {context.get_time():.6f} s: " + (
            str(e).splitlines()[0] if str(e) else e.__class__.__name__)
    channels = collect_channels(built, context)
    if start is not None:
        channels = pd.concat([start.channels, channels], ignore_index=True)
    x = built.gas.get_state(gas_context)
    metrics: dict[str, float] = {}
    if len(channels) > 1:
        metrics.update(bag_metrics(built, channels, x0, x, scenario.airbag.fire_time_s))
    if built.occupant is not None and status == "ok":
        metrics.update(load_metrics(channels, scenario.airbag.fire_time_s))
        try:
            metrics.update(injury_metrics(built.occupant.spec, channels,
                                          scenario.airbag.fire_time_s))
        except ValueError as e:
            status, reason = "failed", f"injury criteria: {e}"
    # Times a bag may never reach, and the in-place share of a run shorter than 35 ms.
    may_be_nan = ("bag_time_to_full_s", "bag_time_to_unfolded_s", "bag_time_in_place_s",
                  "bag_in_place_fraction_35ms", "bag_volume_fraction_35ms")
    finite = all(math.isfinite(v) for k, v in metrics.items()
                 if k not in may_be_nan and not isinstance(v, str))
    if status == "ok" and not (finite and np.isfinite(channels.to_numpy()).all()):
        status, reason = "failed", "non-finite values in the results"
    metrics["wall_time_s"] = time.perf_counter() - wall_start
    return RunResult(status, reason, channels, metrics)
