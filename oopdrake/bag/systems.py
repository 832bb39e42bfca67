"""The airbag of a scenario in a diagram: its panels in the plant, then its systems wired.

* :func:`add_bag_panels` (before Finalize): the panel membrane of the scenario's layout under
  its module frame (:func:`oopdrake.bag.membrane.add_bag`);
* :func:`add_airbag_systems` (after Finalize): the gas (:class:`~oopdrake.gas.airbag.AirbagGas`),
  the bag's geometry, the side-wall spill and the membrane load, closing the loop
  plant → geometry → gas → load → plant;
* :func:`add_bag_load_on_occupant`: the bag's force on each body region of the occupant (a
  sensor: it reads the contact results and acts on nothing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import GeometrySet, Role
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from oopdrake.bag.layout import BagLayout
from oopdrake.bag.membrane import (
    BagGeometry,
    BagHandles,
    MembraneLoad,
    MembraneProperties,
    PanelContact,
    add_bag,
)
from oopdrake.bag.occupant_load import BagLoadOnOccupant
from oopdrake.bag.panel_contacts import PanelContacts
from oopdrake.bag.spill import SideWallSpill
from oopdrake.gas import thermo
from oopdrake.gas.airbag import AirbagGas
from oopdrake.gas.inflator import INFLATOR_TEMPERATURE_K, MassFlowCurve, reference_curve
from oopdrake.gas.model import GasParameters, Vent
from oopdrake.scenario import Scenario, pose_to_transform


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


def add_bag_panels(plant, scene_graph, mount, scenario: Scenario) -> BagHandles:
    """The scenario's panel membrane under ``mount`` at the module pose (before Finalize)."""
    bag = scenario.airbag
    return add_bag(plant, scene_graph, bag_layout(scenario), mount,
                   pose_to_transform(bag.module_pose),
                   MembraneProperties(face_tension_radius_m=bag.face_tension_radius_m,
                                      side_wall_spill=bag.spill == "side_walls",
                                      spill_edge_spacing_m=bag.spill_edge_spacing_m,
                                      spill_hold_gate_m=bag.spill_hold_gate_m,
                                      spill_section_points=bag.spill_section_points,
                                      side_wall_m=bag.side_wall_height_m or None),
                   PanelContact(hydroelastic_modulus_pa=bag.panel_hydroelastic_modulus_pa,
                                rigid=bag.panel_contact == "rigid"))


@dataclass
class AirbagSystems:
    """The bag's systems in a diagram and the module's pose in the world."""

    gas: AirbagGas
    geometry: BagGeometry
    load: MembraneLoad
    spill: SideWallSpill
    contacts: PanelContacts
    X_WM: RigidTransform

    @property
    def axis_W(self) -> np.ndarray:
        """The deployment axis (the module frame's z) in the world."""
        return self.X_WM.rotation().col(2)


def add_airbag_systems(builder: DiagramBuilder, plant, scene_graph, bag: BagHandles, mount,
                       scenario: Scenario) -> AirbagSystems:
    """Add and wire the gas, geometry, spill, panel-contact and membrane-load systems (after
    Finalize)."""
    layout = bag.layout
    step_s = plant.time_step()
    X_WM = plant.CalcRelativeTransform(plant.CreateDefaultContext(), plant.world_frame(),
                                       bag.module_frame)
    gas = builder.AddNamedSystem("airbag_gas", AirbagGas(
        gas_parameters(scenario),
        layout.volume_m3(np.full(layout.n_panels, layout.initial_depth_m)), step_s))
    p_amb = gas.model.p.ambient_pressure_pa
    geometry = builder.AddNamedSystem("bag_geometry", BagGeometry(bag))
    contacts = builder.AddNamedSystem("panel_contacts", PanelContacts(
        bag.geometry_ids, [joint.child_body().index() for joint in bag.joints]))
    load = builder.AddNamedSystem("membrane_load", MembraneLoad(plant, bag, p_amb))
    mount_ids = plant.GetCollisionGeometriesForBody(mount.body())
    inspector = scene_graph.model_inspector()
    proximity = inspector.GetGeometryIds(GeometrySet(inspector.GetAllGeometryIds()),
                                         Role.kProximity)
    ignored = {*bag.geometry_ids, *mount_ids}
    obstacles = [gid for gid in proximity if gid not in ignored]
    spill = builder.AddNamedSystem("side_wall_spill", SideWallSpill(
        bag.spill, X_WM, ignored, p_amb, step_s,
        obstacles={gid: inspector.GetShape(gid) for gid in obstacles},
        body_of_geometry={gid: plant.GetBodyFromFrameId(inspector.GetFrameId(gid)).index()
                          for gid in obstacles},
        plant_state_size=plant.num_multibody_states(),
        gate_m=bag.membrane.spill_hold_gate_m,
        section_points=bag.membrane.spill_section_points))
    panel_state = plant.get_state_output_port(bag.model_instance)
    # Plant → spill: which edge the obstacles hold, and the sections of the lobes under them.
    builder.Connect(scene_graph.get_query_output_port(), spill.GetInputPort("geometry_query"))
    builder.Connect(panel_state, spill.GetInputPort("panel_state"))
    builder.Connect(gas.GetOutputPort("pressure_pa"), spill.GetInputPort("pressure_pa"))
    builder.Connect(plant.get_body_poses_output_port(), spill.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    spill.GetInputPort("body_spatial_velocities"))
    builder.Connect(plant.get_state_output_port(), spill.GetInputPort("plant_state"))
    # Spill → plant: the lobes push the obstacles where they lie on them.
    builder.Connect(spill.GetOutputPort("lobe_forces"),
                    plant.get_applied_spatial_force_input_port())
    # Plant and spill → geometry → gas: volume, its rate and the leaking fabric.
    builder.Connect(panel_state, geometry.GetInputPort("panel_state"))
    builder.Connect(plant.get_contact_results_output_port(),
                    contacts.GetInputPort("contact_results"))
    builder.Connect(contacts.GetOutputPort("patches"), geometry.GetInputPort("panel_contacts"))
    for target in (geometry, load):
        builder.Connect(spill.GetOutputPort("state"), target.GetInputPort("spill_state"))
        builder.Connect(spill.GetOutputPort("section"), target.GetInputPort("spill_section"))
    builder.Connect(spill.GetOutputPort("section_rate_m2_per_s"),
                    geometry.GetInputPort("spill_section_rate_m2_per_s"))
    for name in ("volume_m3", "dvdt_m3_per_s", "leak_area_m2"):
        builder.Connect(geometry.GetOutputPort(name), gas.GetInputPort(name))
    # Gas → load → plant: pressure, face tension and straps on the panels.
    builder.Connect(gas.GetOutputPort("pressure_pa"), load.GetInputPort("pressure_pa"))
    builder.Connect(panel_state, load.GetInputPort("panel_state"))
    builder.Connect(load.GetOutputPort("panel_forces_n"),
                    plant.get_actuation_input_port(bag.model_instance))
    return AirbagSystems(gas, geometry, load, spill, contacts, X_WM)


def add_bag_load_on_occupant(builder: DiagramBuilder, plant, bag: BagHandles,
                             occupant_instance, airbag: AirbagSystems) -> BagLoadOnOccupant:
    """The bag's force on each body region of the occupant: its panels' contact and its lobes'
    push."""
    sensor = builder.AddNamedSystem("bag_load_on_occupant", BagLoadOnOccupant(
        plant, bag, occupant_instance, airbag.axis_W))
    builder.Connect(airbag.contacts.GetOutputPort("patches"),
                    sensor.GetInputPort("panel_contacts"))
    builder.Connect(airbag.spill.GetOutputPort("lobe_forces"),
                    sensor.GetInputPort("lobe_forces"))
    return sensor
