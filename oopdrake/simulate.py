"""Build the Drake diagram of a scenario and run it.

``build_diagram`` reads top to bottom, one stage per line (Drake's ``hardware_sim`` style):
plant → fixture directives → bag panels → occupant → finalize → airbag systems → occupant
systems → loggers → visualiser. The bag's systems are wired in :mod:`oopdrake.bag.systems`,
the occupant's in :mod:`oopdrake.occupant`; ``run_scenario`` simulates and scores a run.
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
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, DiagramBuilder, EventStatus
from pydrake.systems.primitives import VectorLogSink

from oopdrake.bag.membrane import BagGeometry, BagHandles
from oopdrake.bag.metrics import bag_metrics
from oopdrake.bag.occupant_load import BagLoadOnOccupant, load_metrics
from oopdrake.bag.spill_view import LobeView
from oopdrake.bag.systems import (
    AirbagSystems,
    add_airbag_systems,
    add_bag_load_on_occupant,
    add_bag_panels,
)
from oopdrake.bag.tension_constraints import install_tension_monitor
from oopdrake.errors import UserError
from oopdrake.gas.airbag import LOG_CHANNELS as GAS_CHANNELS
from oopdrake.gas.airbag import AirbagGas
from oopdrake.occupant.criteria import injury_metrics, sensor_channels
from oopdrake.occupant.dummies import PACKAGE_XML
from oopdrake.occupant.placement import Occupant, add_occupant, add_occupant_systems
from oopdrake.scenario import AirbagConfig, Scenario, scenario_parameters


@dataclass
class Built:
    """A built diagram and the handles to read it."""

    diagram: object
    plant: object
    scene_graph: object
    bag: BagHandles
    airbag: AirbagSystems
    loggers: dict[str, tuple[VectorLogSink, tuple[str, ...]]]
    visualizer: object | None = None
    occupant: Occupant | None = None

    @property
    def gas(self) -> AirbagGas:
        """The bag's gas system."""
        return self.airbag.gas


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


def add_directives(plant, scenario: Scenario) -> Parser:
    """The fixture and interior of the scenario's model directives; the parser for the rest."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    except RuntimeError as e:
        raise UserError(f"directives: {str(e).splitlines()[0]}") from e
    return parser


def finalize(plant, mount, scenario: Scenario) -> None:
    """Finalize the plant; the bag's mount must then be fixed to the world."""
    plant.Finalize()
    if not plant.IsAnchored(mount.body()):
        raise UserError(f"airbag.mount_frame {scenario.airbag.mount_frame!r} must be fixed "
                        "to the world")


def add_models(builder: DiagramBuilder, scenario: Scenario) -> Models:
    """The plant stages of :func:`build_diagram`: plant, directives, bag panels, occupant,
    finalize (also the bare plant of ``tools/benchmark.py``)."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    parser = add_directives(plant, scenario)
    mount = _frame(plant, scenario.airbag.mount_frame)
    bag = add_bag_panels(plant, scene_graph, mount, scenario)
    occupant = add_occupant(plant, scene_graph, parser, scenario) if scenario.dummy else None
    finalize(plant, mount, scenario)
    return Models(plant, scene_graph, bag, mount, occupant)


def build_diagram(scenario: Scenario, meshcat: Meshcat | None = None,
                  publish_period_s: float | None = None) -> Built:
    """Assemble plant, fixture, bag, occupant, their systems and the loggers of a scenario."""
    builder = DiagramBuilder()
    models = add_models(builder, scenario)  # plant → directives → bag → occupant → finalize
    plant, bag, occupant = models.plant, models.bag, models.occupant
    airbag = add_airbag_systems(builder, plant, models.scene_graph, bag, models.mount, scenario)
    occupant_load = None
    if occupant is not None:
        add_occupant_systems(builder, plant, occupant)
        occupant_load = add_bag_load_on_occupant(builder, plant, bag, occupant.instance, airbag)
    loggers = add_loggers(builder, plant, bag, airbag, occupant_load, plant.time_step())
    visualizer = (add_visualizer(builder, plant, models.scene_graph, bag, airbag, meshcat,
                                 publish_period_s or 1 / 64) if meshcat is not None else None)
    return Built(builder.Build(), plant, models.scene_graph, bag, airbag, loggers,
                 visualizer, occupant)


def add_loggers(builder: DiagramBuilder, plant, bag: BagHandles, airbag: AirbagSystems,
                occupant_load: BagLoadOnOccupant | None, period_s: float
                ) -> dict[str, tuple[VectorLogSink, tuple[str, ...]]]:
    """One sample per plant step of the gas, the bag's geometry, each panel and the bag's load
    on the occupant (the dummy's own channels are logged by its sensor system)."""
    n = bag.layout.n_panels
    panel_names = tuple(f"panel_{i}_travel_m" for i in range(n)) + tuple(
        f"panel_{i}_velocity_mps" for i in range(n))
    blocked_names = tuple(f"panel_{i}_blocked_m2" for i in range(n))
    loggers: dict[str, tuple[VectorLogSink, tuple[str, ...]]] = {}
    for key, port, names in (
        ("gas", airbag.gas.GetOutputPort("log"), GAS_CHANNELS),
        ("geometry", airbag.geometry.GetOutputPort("log"), BagGeometry.LOG_CHANNELS),
        ("panels", plant.get_state_output_port(bag.model_instance), panel_names),
        ("blocked", airbag.geometry.GetOutputPort("blocked_per_panel_m2"), blocked_names),
        *((("occupant_load", occupant_load.GetOutputPort("loads_n"),
            BagLoadOnOccupant.CHANNELS),) if occupant_load is not None else ()),
    ):
        sink = builder.AddNamedSystem(f"log_{key}", VectorLogSink(port.size(), period_s))
        builder.Connect(port, sink.get_input_port())
        loggers[key] = (sink, names)
    return loggers


def add_visualizer(builder: DiagramBuilder, plant, scene_graph, bag: BagHandles,
                   airbag: AirbagSystems, meshcat: Meshcat, period_s: float):
    """Meshcat: the scene's illustration geometry, the side-wall lobes and a camera on the bag."""
    params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=period_s)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    lobes = builder.AddNamedSystem("lobe_view", LobeView(
        meshcat, bag.layout, bag.spill, airbag.X_WM, period_s))
    builder.Connect(airbag.spill.GetOutputPort("state"), lobes.GetInputPort("spill_state"))
    builder.Connect(airbag.spill.GetOutputPort("section"), lobes.GetInputPort("spill_section"))
    builder.Connect(plant.get_state_output_port(bag.model_instance),
                    lobes.GetInputPort("panel_state"))
    # Look at the middle of the inflated bag from the front-left, slightly above.
    target = airbag.X_WM.translation() + 0.5 * bag.layout.strap_length_m * airbag.axis_W
    meshcat.SetCameraPose(target + np.array([0.9, -0.9, 0.45]), target)
    return visualizer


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


def new_simulator(built: Built) -> Simulator:
    """A simulator of a built diagram with the bag's face-tension constraints kept at the
    tension's implicit part between steps (:mod:`oopdrake.bag.tension_constraints`; idle, out
    of the solver's problem, while the explicit load carries the whole tension). Add a monitor
    of your own with :func:`add_monitor`, not ``set_monitor``, which would replace that one."""
    simulator = Simulator(built.diagram)
    if built.bag.tension_constraints is not None:
        install_tension_monitor(simulator, built.plant, built.bag.tension_constraints,
                                built.gas, built.airbag.load)
    return simulator


_STOPPING = (EventStatus.Severity.kReachedTermination, EventStatus.Severity.kFailed)


def add_monitor(simulator: Simulator, monitor) -> None:
    """Run ``monitor`` after every step, after the monitor the simulator already has; the
    first one to return a non-succeeded status decides the step's."""
    first = simulator.get_monitor()
    if first is None:
        simulator.set_monitor(monitor)
        return

    def both(context):
        status = first(context)
        if status is not None and status.severity() in _STOPPING:
            return status
        return monitor(context)

    simulator.set_monitor(both)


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
    simulator = new_simulator(built)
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
    simulator = new_simulator(built)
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
        metrics.update(bag_metrics(channels, built.bag.layout, built.gas.model,
                                   built.airbag.load, x0, x, scenario.airbag.fire_time_s))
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
