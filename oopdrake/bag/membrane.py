"""The bag membrane in a MultibodyPlant: panels on prismatic joints, straps, pressure loads.

``add_bag`` puts the panels of a :class:`BagLayout` into a plant under a module frame that a
scenario welds to a wall or a seat back. Two small LeafSystems close the loop with the gas:

* :class:`BagGeometry`  panel state, side-wall lobes (+ contact results) → volume, dV/dt,
  leaking fabric area, the contact patch on each panel
* :class:`MembraneLoad` gauge pressure, panel state and lobes → the axial force on every
  panel (pressure × panel area, the lobes' pressure on the edge panels, the face tension and
  the elastic strap that limits each panel's travel), one vector into the bag's actuation
  input (a joint actuator per panel)

A third, :class:`oopdrake.bag.spill.SideWallSpill`, holds the lobes a blocked bag spreads
into sideways (``oopdrake.bag.spill``).

Every number with its source or reason is listed in ``models/README.md`` (section "Airbag").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common import MemoryFile
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    GeometrySet,
    InMemoryMesh,
    Mesh,
    ProximityProperties,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    CalcContactFrictionFromSurfaceProperties,
    CoulombFriction,
    MultibodyPlant,
)
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    Frame,
    ModelInstanceIndex,
    PrismaticJoint,
    SpatialInertia,
)
from pydrake.systems.framework import Context, LeafSystem, ValueProducer

from oopdrake.bag.layout import DEFAULT_FACE_TENSION_RADIUS_M, BagLayout
from oopdrake.bag.lobe_section import SECTION_POINTS
from oopdrake.bag.panel_contacts import Patches
from oopdrake.bag.spill import EDGE_SAMPLE_SPACING_M, HOLD_GATE_M, SpillGeometry
from oopdrake.bag.tension_constraints import TensionConstraints, implicit_tension_supported
from oopdrake.errors import UserError
from oopdrake.memo import LastValue, bitwise_key


@dataclass(frozen=True)
class MembraneProperties:
    """Mass and strap properties of the bag fabric (SI)."""

    #: Membrane thickness, m (docs/study.md §3: 0.5 mm).
    fabric_thickness_m: float = 0.5e-3
    #: Bulk density of the woven, coated fabric, kg/m³ (assumption: ~45 % of solid nylon 6,6's
    #: 1140 kg/m³ for a woven fabric → 0.25 kg/m², typical of 470–700 dtex coated bag fabric).
    fabric_density_kg_per_m3: float = 500.0
    #: Axial stiffness EA of one strap (tether), N (assumption: a 2 cm nylon tether strip with
    #: ~18 kN per unit strain, so a strap at the study's peak load of ~100 N stretches < 1 %).
    strap_axial_stiffness_n: float = 18_000.0
    #: Number of straps in the bag (docs/study.md §3: twelve). Their stiffness is shared over the
    #: panels, so the bag's total strap stiffness does not change with the panel grid.
    strap_count: int = 12
    #: Damping ratio of a stretched strap with its panel (assumption: fabric hysteresis ~0.3).
    strap_damping_ratio: float = 0.3
    #: Radius of curvature R of the pressurised face, m: the face carries the membrane tension
    #: T = Δp·R of the Laplace law, which pulls neighbouring panels towards a common depth.
    #: 0 disables the coupling.
    face_tension_radius_m: float = DEFAULT_FACE_TENSION_RADIUS_M
    #: Whether a blocked face spreads its slack side walls sideways (``oopdrake.bag.spill``);
    #: False keeps the plain column of panels.
    side_wall_spill: bool = True
    #: Spacing of the spill's edge points, m (``oopdrake.bag.spill.EDGE_SAMPLE_SPACING_M``).
    spill_edge_spacing_m: float = EDGE_SAMPLE_SPACING_M
    #: How close the obstacle in front of an edge point must come to the face edge to hold
    #: it, m (``oopdrake.bag.spill.HOLD_GATE_M``).
    spill_hold_gate_m: float = HOLD_GATE_M
    #: Gauss points per smooth piece of a lobe's section
    #: (``oopdrake.bag.lobe_section.SECTION_POINTS``).
    spill_section_points: int = SECTION_POINTS
    #: Height of the side walls, m, the fabric a lobe spreads (``SpillGeometry.side_wall_m``);
    #: None: the strap length.
    side_wall_m: float | None = None

    def __post_init__(self) -> None:
        """Physical sanity of a directly built membrane (the scenario's ranges are checked on
        its own fields, oopdrake.scenario)."""
        for name in ("fabric_thickness_m", "fabric_density_kg_per_m3", "strap_axial_stiffness_n",
                     "spill_edge_spacing_m", "spill_hold_gate_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise UserError(f"MembraneProperties.{name} = {value} must be finite and > 0")
        if not (isinstance(self.spill_section_points, int) and self.spill_section_points >= 1):
            raise UserError(f"MembraneProperties.spill_section_points = "
                            f"{self.spill_section_points} must be an integer >= 1")
        if not (isinstance(self.strap_count, int) and self.strap_count >= 1):
            raise UserError(f"MembraneProperties.strap_count = {self.strap_count} must be an "
                            "integer >= 1")
        for name in ("face_tension_radius_m", "strap_damping_ratio"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise UserError(f"MembraneProperties.{name} = {value} must be finite and >= 0")

    @property
    def areal_density_kg_per_m2(self) -> float:
        """Fabric mass per area."""
        return self.fabric_thickness_m * self.fabric_density_kg_per_m3


@dataclass(frozen=True)
class PanelContact:
    """Contact geometry of a panel: a rigid plate at the face, or a compliant box behind it."""

    #: Thickness of the compliant contact box behind the face, m (assumption: thick enough for
    #: a well-resolved pressure field, thin next to the strap length).
    thickness_m: float = 0.02
    #: Hydroelastic modulus, Pa (assumption: the taut fabric over gas; calibrated in the
    #: Heidelberg scenario so the gas, not the panel, sets the contact stiffness).
    hydroelastic_modulus_pa: float = 2.0e6
    #: Mesh resolution hint, m (coarse for speed: a box needs few elements).
    resolution_hint_m: float = 0.02
    #: Hunt–Crossley dissipation, s/m (assumption: fabric on flesh, lightly damped).
    hunt_crossley_dissipation_s_per_m: float = 5.0
    #: SAP relaxation time, s (assumption; read by the SAP-family solvers).
    relaxation_time_s: float = 0.002
    #: Coulomb friction of fabric on dummy skin or clothing (assumption: 0.4).
    friction: float = 0.4
    #: Rigid-hydroelastic panels: a one-sided plate, the panel face itself (the compliance is
    #: then the occupant's flesh and the gas). A plate pushes only along the deployment axis
    #: (plus friction), as a membrane does; a rigid box would sink into soft flesh and push
    #: across the axis with its side walls (docs/convergence.md).
    rigid: bool = True


def panel_plate(width_m: float, height_m: float) -> Mesh:
    """A one-sided square plate in the panel's x–y plane, normal +z (towards the occupant)."""
    x, y = 0.5 * width_m, 0.5 * height_m
    obj = (f"v {-x!r} {-y!r} 0\nv {x!r} {-y!r} 0\nv {x!r} {y!r} 0\nv {-x!r} {y!r} 0\n"
           "f 1 2 3\nf 1 3 4\n")
    return Mesh(InMemoryMesh(mesh_file=MemoryFile(obj, ".obj", "panel_plate.obj")))


def combined_friction(inspector, id_a, id_b) -> float:
    """Dynamic friction of a contact pair, Drake's rule 2·μa·μb / (μa + μb), from the two
    geometries' proximity properties (the panels' μ with the dummy's skin, for instance)."""
    a, b = (inspector.GetProximityProperties(g).GetProperty("material", "coulomb_friction")
            for g in (id_a, id_b))
    return CalcContactFrictionFromSurfaceProperties(a, b).dynamic_friction()


@dataclass
class BagHandles:
    """What a diagram needs to know about a bag added to a plant."""

    layout: BagLayout
    membrane: MembraneProperties
    model_instance: ModelInstanceIndex
    module_frame: Frame
    joints: list[PrismaticJoint]
    panel_mass_kg: float
    geometry_ids: list
    spill: SpillGeometry
    #: The face tension's implicit part (None: a plant whose solver cannot take it, or no
    #: face tension; the explicit tension is then capped at the step's limit).
    tension_constraints: TensionConstraints | None = None

    def panel_bodies(self, plant: MultibodyPlant) -> list:
        """The panel bodies, in layout order."""
        return [j.child_body() for j in self.joints]


def panel_mass_kg(layout: BagLayout, membrane: MembraneProperties) -> float:
    """Moving fabric mass per panel: faces and side walls of the full bag, shared equally."""
    return membrane.areal_density_kg_per_m2 * layout.full_fabric_area_m2() / layout.n_panels


def panel_strap_stiffness_n_per_m(layout: BagLayout, membrane: MembraneProperties) -> float:
    """Strap stiffness acting on one panel, N/m: the bag's straps (EA / L each) shared equally.

    With the study's 3 × 4 grid every panel has its own strap; a finer grid splits the same
    straps, so the strap frequency sqrt(k / m) of a panel does not depend on the grid.
    """
    total = membrane.strap_count * membrane.strap_axial_stiffness_n / layout.strap_length_m
    return total / layout.n_panels


def add_bag(
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    layout: BagLayout,
    mount_frame: Frame,
    X_FM: RigidTransform,
    membrane: MembraneProperties | None = None,
    contact: PanelContact | None = None,
    name: str = "airbag",
) -> BagHandles:
    """Add the bag's panels under a module frame M at X_FM from ``mount_frame`` (before Finalize).

    The module frame's +z is the deployment axis; its x–y plane holds the footprint.
    """
    membrane = membrane or MembraneProperties()
    contact = contact or PanelContact()
    instance = plant.AddModelInstance(name)
    module = plant.AddFrame(FixedOffsetFrame(f"{name}_module", mount_frame, X_FM, instance))
    a, b = layout.panel_width_m, layout.panel_height_m
    m = panel_mass_kg(layout, membrane)
    props = ProximityProperties()
    AddContactMaterial(contact.hunt_crossley_dissipation_s_per_m, None,
                       CoulombFriction(contact.friction, contact.friction), props)
    if contact.rigid:
        AddRigidHydroelasticProperties(contact.resolution_hint_m, props)
    else:
        AddCompliantHydroelasticProperties(contact.resolution_hint_m,
                                           contact.hydroelastic_modulus_pa, props)
    props.AddProperty("material", "relaxation_time", contact.relaxation_time_s)
    plate = panel_plate(a, b)
    joints: list[PrismaticJoint] = []
    ids = []
    face_color = np.array([0.95, 0.95, 0.9, 1.0])
    for i, (cx, cy) in enumerate(layout.panel_centres_m()):
        body = plant.AddRigidBody(
            f"panel_{i}", instance,
            SpatialInertia.SolidBoxWithMass(m, a, b, membrane.fabric_thickness_m))
        rail = plant.AddFrame(FixedOffsetFrame(f"panel_{i}_rail", module,
                                               RigidTransform([cx, cy, 0.0]), instance))
        joint = plant.AddJoint(PrismaticJoint(
            f"panel_{i}_joint", rail, body.body_frame(), [0.0, 0.0, 1.0],
            pos_lower_limit=layout.min_depth_m))
        joint.set_default_translation(layout.initial_depth_m)
        plant.AddJointActuator(f"panel_{i}_load", joint)  # the membrane load (MembraneLoad)
        joints.append(joint)
        if contact.rigid:
            X_BG, shape = RigidTransform(), plate
        else:
            X_BG = RigidTransform([0.0, 0.0, -0.5 * contact.thickness_m])
            shape = Box(0.98 * a, 0.98 * b, contact.thickness_m)
        ids.append(plant.RegisterCollisionGeometry(body, X_BG, shape, f"panel_{i}_contact",
                                                   props))
        # One opaque column per panel, its front the face, reaching back a strap length: the
        # local bag depth shows where it stands out of the module.
        L = layout.strap_length_m
        plant.RegisterVisualGeometry(body, RigidTransform([0.0, 0.0, -0.5 * L]),
                                     Box(a, b, L), f"panel_{i}_face", face_color)
    mount_ids = plant.GetCollisionGeometriesForBody(mount_frame.body())
    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(ids)))
    if mount_ids:
        manager.Apply(CollisionFilterDeclaration().ExcludeBetween(GeometrySet(ids),
                                                                  GeometrySet(mount_ids)))
    spill = SpillGeometry.of(layout, membrane.areal_density_kg_per_m2,
                             enabled=membrane.side_wall_spill,
                             edge_spacing_m=membrane.spill_edge_spacing_m,
                             side_wall_m=membrane.side_wall_m)
    constraints = None
    if membrane.face_tension_radius_m > 0.0 and implicit_tension_supported(plant):
        constraints = TensionConstraints.add(plant, layout, [j.child_body() for j in joints])
    return BagHandles(layout, membrane, instance, module, joints, m, ids, spill, constraints)


class BagGeometry(LeafSystem):
    """Panel state (q, v) and side-wall lobes → bag volume, dV/dt, the fabric that can leak.

    Inputs: ``panel_state`` (2n: travels m, velocities m/s), ``spill_state`` (the lobes of
    :class:`oopdrake.bag.spill.SideWallSpill`), optional ``panel_contacts`` (the panels'
    patches, :class:`oopdrake.bag.panel_contacts.PanelContacts`), optional ``spill_section``
    and ``spill_section_rate_m2_per_s`` (the lobes' sections and their rates from the bodies'
    motion, :class:`oopdrake.bag.spill.SideWallSpill`; without them every lobe is its face
    edge's stadium).
    Outputs: ``volume_m3`` and ``dvdt_m3_per_s`` (panel columns plus lobes),
    ``leak_area_m2``, ``blocked_per_panel_m2`` (n), and ``log`` =
    [V, dV/dt, fabric area, blocked area, mean travel, max travel, unfolded fraction,
    lobe volume, lobe area] — a panel is unfolded once it has reached 95 % of its strap
    length or touches something. The lobes lie between the mount and an obstacle: they
    leak nothing.
    Contact blocks fabric: a panel face touching something leaks only outside the contact
    patch (blocked area = contact patch area, at most the panel face; a point contact, rigid
    panel on a rigid obstacle, blocks the whole face).
    """

    LOG_CHANNELS = ("bag_volume_m3", "bag_dvdt_m3_per_s", "bag_fabric_area_m2",
                    "bag_blocked_area_m2", "bag_mean_travel_m", "bag_max_travel_m",
                    "bag_unfolded_fraction", "bag_spill_volume_m3", "bag_spill_area_m2")
    #: A panel is unfolded once it reaches this fraction of its strap length, or touches.
    UNFOLDED_TRAVEL_FRACTION = 0.95

    def __init__(self, handles: BagHandles) -> None:
        super().__init__()
        self._layout = handles.layout
        self._spill = handles.spill
        n = handles.layout.n_panels
        self._n = n
        self._state = self.DeclareVectorInputPort("panel_state", 2 * n)
        self._lobes = self.DeclareVectorInputPort("spill_state", handles.spill.state_size)
        self._contact = self.DeclareAbstractInputPort("panel_contacts",
                                                      AbstractValue.Make(Patches()))
        # Optional: the lobes' sections and their rates (SideWallSpill); without them every
        # lobe is its face edge's stadium.
        self._section = self.DeclareVectorInputPort("spill_section",
                                                    3 * handles.spill.n_samples)
        self._section_rate = self.DeclareVectorInputPort("spill_section_rate_m2_per_s",
                                                         handles.spill.n_samples)
        state = {self.input_port_ticket(self._state.get_index()),
                 self.input_port_ticket(self._lobes.get_index()),
                 self.input_port_ticket(self._section.get_index()),
                 self.input_port_ticket(self._section_rate.get_index())}
        contact = {self.input_port_ticket(self._contact.get_index())}
        both = state | contact
        self._blocked_cache = self.DeclareCacheEntry(
            "blocked_per_panel_m2",
            ValueProducer(allocate=AbstractValue.Make(np.zeros(n)).Clone,
                          calc=self._calc_blocked_per_panel),
            prerequisites_of_calc=contact)
        self.DeclareVectorOutputPort("volume_m3", 1, self._calc_volume,
                                     prerequisites_of_calc=state)
        self.DeclareVectorOutputPort("dvdt_m3_per_s", 1, self._calc_dvdt,
                                     prerequisites_of_calc=state)
        self.DeclareVectorOutputPort("leak_area_m2", 1, self._calc_leak,
                                     prerequisites_of_calc=both)
        self.DeclareVectorOutputPort(
            "blocked_per_panel_m2", n,
            lambda context, output: output.SetFromVector(self._blocked_per_panel_m2(context)),
            prerequisites_of_calc=contact)
        self.DeclareVectorOutputPort("log", len(self.LOG_CHANNELS), self._calc_log,
                                     prerequisites_of_calc=both)
        self._volumes: LastValue[tuple[float, float]] = LastValue()
        self._dvdt: LastValue[float] = LastValue()

    def _blocked_per_panel_m2(self, context: Context) -> np.ndarray:
        """Contact patch area on each panel face (m²), once per contact result (cached: the
        leak and the log outputs both read it every step)."""
        return self._blocked_cache.Eval(context)

    def _calc_blocked_per_panel(self, context: Context, value) -> None:
        blocked = value.get_mutable_value()
        blocked[:] = 0.0
        if not self._contact.HasValue(context):
            return
        patches = self._contact.Eval(context)
        for panel, area in zip(patches.panel, patches.area_m2, strict=True):
            blocked[panel] += area
        # A rigid panel on a rigid obstacle falls back to point contact, which has no patch:
        # the panel face is pressed flat against it, so count the whole face as blocked.
        for panel in patches.point_panels:
            blocked[panel] = self._layout.panel_area_m2

    def _blocked_area_m2(self, context: Context) -> float:
        """Blocked fabric of the whole face (m²): each panel's patch, at most its face."""
        blocked = self._blocked_per_panel_m2(context)
        return float(np.minimum(blocked, self._layout.panel_area_m2).sum())

    def _volumes_m3(self, context: Context) -> tuple[float, float]:
        """Panel columns plus lobes, and the lobes alone, m³.

        The volume and its rate are asked for twice a step on the same inputs under different
        cache tickets (by the loggers at a step's end, by the gas at the next step's start):
        the last value is kept with its inputs (:mod:`oopdrake.memo`).
        """
        q = self._state.Eval(context)[: self._n]
        lobe_state, section = self._lobes.Eval(context), self._section_of(context)

        def compute() -> tuple[float, float]:
            lobes = self._spill.volume_m3(lobe_state, q, section)
            return self._layout.volume_m3(q) + lobes, lobes
        return self._volumes.get(bitwise_key(q, lobe_state, section), compute)

    def _dvdt_m3_per_s(self, context: Context) -> float:
        """Rate of the panel columns plus lobes, m³/s (kept as :meth:`_volumes_m3` is)."""
        x = self._state.Eval(context)
        q, v = x[: self._n], x[self._n:]
        rate = (self._section_rate.Eval(context) if self._section_rate.HasValue(context)
                else None)
        lobe_state, section = self._lobes.Eval(context), self._section_of(context)
        return self._dvdt.get(
            bitwise_key(x, lobe_state, section, rate),
            lambda: (self._layout.dvdt_m3_per_s(v)
                     + self._spill.dvdt_m3_per_s(lobe_state, q, v, section, rate)))

    def _section_of(self, context: Context) -> np.ndarray | None:
        return self._section.Eval(context) if self._section.HasValue(context) else None

    def _calc_volume(self, context: Context, output) -> None:
        output.SetAtIndex(0, self._volumes_m3(context)[0])

    def _calc_dvdt(self, context: Context, output) -> None:
        output.SetAtIndex(0, self._dvdt_m3_per_s(context))

    def _calc_leak(self, context: Context, output) -> None:
        q = self._state.Eval(context)[: self._n]
        area = self._layout.fabric_area_m2(q) - self._blocked_area_m2(context)
        output.SetAtIndex(0, max(area, 0.0))

    def _calc_log(self, context: Context, output) -> None:
        q = self._state.Eval(context)[: self._n]
        per_panel = self._blocked_per_panel_m2(context)
        unfolded = (q >= self.UNFOLDED_TRAVEL_FRACTION * self._layout.strap_length_m) | (
            per_panel > 0.0)
        volume, lobe_volume = self._volumes_m3(context)
        output.SetFromVector([
            volume, self._dvdt_m3_per_s(context),
            self._layout.fabric_area_m2(q), self._blocked_area_m2(context),
            float(np.mean(q)), float(np.max(q)), float(np.mean(unfolded)),
            lobe_volume, self._spill.contact_area_m2(self._lobes.Eval(context), q,
                                                     self._section_of(context)),
        ])


@dataclass(frozen=True)
class FaceCoupling:
    """Neighbouring panel pairs (i, j) of a grid: shared edge length and centre distance, m."""

    i: np.ndarray
    j: np.ndarray
    edge_m: np.ndarray
    span_m: np.ndarray

    @classmethod
    def of(cls, layout: BagLayout) -> FaceCoupling:
        """The pairs of a layout."""
        ii, jj, edge = layout.neighbour_pairs()
        centres = layout.panel_centres_m()
        return cls(ii, jj, edge, np.linalg.norm(centres[jj] - centres[ii], axis=1))


def face_tension_forces_n(coupling: FaceCoupling, q_m: np.ndarray,
                          tension_n_per_m: float) -> np.ndarray:
    """Axial force on each panel (N, + outward) from the tension T of the face between panels.

    The fabric between two neighbouring panel centres is a straight strip of width l (the
    shared edge) under tension T; its pull along the deployment axis is T·l·sin θ, with
    sin θ = Δq / √(h² + Δq²) over the centre distance h. Pairs pull equal and opposite, so the
    sum is zero and a level face feels nothing; under a gauge pressure Δp a free span curves
    with radius T / Δp whatever the panel size.
    """
    step = q_m[coupling.j] - q_m[coupling.i]
    pull = tension_n_per_m * coupling.edge_m * step / np.hypot(coupling.span_m, step)
    forces = np.zeros(len(q_m))
    np.add.at(forces, coupling.i, pull)
    np.add.at(forces, coupling.j, -pull)
    return forces


def linear_face_tension_forces_n(coupling: FaceCoupling, q_m: np.ndarray,
                                 tension_n_per_m: float) -> np.ndarray:
    """The small-slope part of :func:`face_tension_forces_n`, T·l·Δq / h between each pair:
    the spring the bag's tension constraints carry (:mod:`oopdrake.bag.tension_constraints`)."""
    pull = tension_n_per_m * (coupling.edge_m / coupling.span_m) * (
        q_m[coupling.j] - q_m[coupling.i])
    forces = np.zeros(len(q_m))
    np.add.at(forces, coupling.i, pull)
    np.add.at(forces, coupling.j, -pull)
    return forces


#: Fraction of the explicit stability limit ω·dt < 2 the panel modes may use (see below).
STABLE_FRACTION = 0.9


def stable_face_tension_n_per_m(layout: BagLayout, membrane: MembraneProperties,
                                time_step_s: float) -> float:
    """Largest face tension, N/m, that the plant's step integrates stably.

    The panel loads are applied at the start of each plant step (explicitly), so the stiffest
    panel mode, neighbours moving in opposite senses with ω² = (4·T·(b/a + a/b) + k_strap) / m,
    must keep ω·dt below 2 (here below ``STABLE_FRACTION`` · 2). Short straps are stiff and
    light panels fast, so a fine grid or a short strap leaves less room for the tension.
    A continuous plant (``time_step_s`` 0) has no such limit.
    """
    if time_step_s <= 0.0:
        return math.inf
    a, b = layout.panel_width_m, layout.panel_height_m
    m = panel_mass_kg(layout, membrane)
    budget = (2.0 * STABLE_FRACTION / time_step_s) ** 2 * m
    budget -= panel_strap_stiffness_n_per_m(layout, membrane)
    return max(budget, 0.0) / (4.0 * (b / a + a / b))


class MembraneLoad(LeafSystem):
    """Gauge pressure and panel state → the force on every panel along the deployment axis.

    Force on panel i (N, along module +z): (p − p_amb)·(A_panel + ∂V_lobes/∂q_i) + strap_i +
    tension_i, where the lobes are the side walls a blocked face spreads
    (:meth:`oopdrake.bag.spill.SpillGeometry.volume_gradient_m2`), the
    strap is a one-sided spring-damper, −k·(q − L) − c·v while q > L, never pushing (k: the
    bag's straps' EA / L shared over the panels, :func:`panel_strap_stiffness_n_per_m`), and
    the tension is the face's pull towards its neighbours (:func:`face_tension_forces_n`) with
    T = (p − p_amb)·R. Up to :func:`stable_face_tension_n_per_m` of the plant's step it is
    applied here; the excess goes to the bag's distance constraints, which the solver treats
    implicitly (:mod:`oopdrake.bag.tension_constraints`: their linear spring acts there, the
    rest of the excess's pull here). A plant without them caps T at the step's limit.
    Inputs: ``pressure_pa`` (absolute), ``panel_state`` (2n), ``spill_state``. Output:
    ``panel_forces_n`` (n, N), for the bag's actuation input port: each panel's prismatic joint
    has an actuator (:func:`add_bag`), so the forces enter the plant as one generalized-force
    vector rather than n spatial forces a step.
    The module frame must not move (welded to the world directly or through welds).
    """

    def __init__(self, plant: MultibodyPlant, handles: BagHandles,
                 ambient_pressure_pa: float) -> None:
        super().__init__()
        layout, membrane = handles.layout, handles.membrane
        self._n = layout.n_panels
        self._area = layout.panel_area_m2
        self._p_amb = ambient_pressure_pa
        self._strap = layout.strap_length_m
        self._k = panel_strap_stiffness_n_per_m(layout, membrane)
        self._c = 2.0 * membrane.strap_damping_ratio * math.sqrt(self._k * handles.panel_mass_kg)
        self._radius = membrane.face_tension_radius_m
        self._coupling = FaceCoupling.of(layout)
        self._spill = handles.spill
        self._explicit_tension = stable_face_tension_n_per_m(layout, membrane,
                                                             plant.time_step())
        self._implicit = handles.tension_constraints is not None
        self._pressure = self.DeclareVectorInputPort("pressure_pa", 1)
        self._state = self.DeclareVectorInputPort("panel_state", 2 * self._n)
        self._lobes = self.DeclareVectorInputPort("spill_state", handles.spill.state_size)
        # Optional: the lobes' sections (SideWallSpill).
        self._section = self.DeclareVectorInputPort("spill_section",
                                                    3 * handles.spill.n_samples)
        self.DeclareVectorOutputPort("panel_forces_n", self._n, self._calc)

    def face_tension_n_per_m(self, pressure_pa: np.ndarray | float) -> np.ndarray:
        """Laplace tension of the face, N/m, for absolute pressures (before the stability cap)."""
        return np.maximum(np.asarray(pressure_pa) - self._p_amb, 0.0) * self._radius

    @property
    def max_face_tension_n_per_m(self) -> float:
        """The cap on the face tension at the plant's step, N/m: none (inf) when the excess
        over the explicit limit goes to the implicit constraints."""
        return math.inf if self._implicit else self._explicit_tension

    def implicit_tension_n_per_m(self, pressure_pa: float) -> float:
        """The part of the face tension, N/m, past the explicit limit that the bag's
        constraints carry (0 without them)."""
        if not self._implicit:
            return 0.0
        return max(float(self.face_tension_n_per_m(pressure_pa)) - self._explicit_tension, 0.0)

    def panel_forces_n(self, pressure_pa: float, q_m: np.ndarray, v_mps: np.ndarray,
                       lobes: np.ndarray | None = None,
                       section: np.ndarray | None = None) -> np.ndarray:
        """Axial force on each panel (N, + outward) through its actuator (with the bag's
        tension constraints active, their linear spring is not in it: add
        :func:`linear_face_tension_forces_n` of
        :meth:`implicit_tension_n_per_m` for the whole load); ``lobes`` is the spill state
        (none open when omitted), ``section`` its edge points' lobe sections (every lobe its edge's
        stadium when omitted)."""
        stretch = q_m - self._strap
        strap = np.where(stretch > 0.0, -self._k * stretch - self._c * v_mps, 0.0)
        strap = np.minimum(strap, 0.0)
        area = self._area
        if lobes is not None:
            area = area + self._spill.volume_gradient_m2(lobes, q_m, section)
        forces = (pressure_pa - self._p_amb) * area + strap
        tension = float(self.face_tension_n_per_m(pressure_pa))
        if not self._implicit:
            tension = min(tension, self._explicit_tension)
        if tension > 0.0:  # none without a radius, below ambient, or with no room in the step
            forces += face_tension_forces_n(self._coupling, q_m, tension)
        excess = self.implicit_tension_n_per_m(pressure_pa)
        if excess > 0.0:  # its linear spring acts through the constraints
            forces -= linear_face_tension_forces_n(self._coupling, q_m, excess)
        return forces

    def _calc(self, context: Context, output) -> None:
        x = self._state.Eval(context)
        section = self._section.Eval(context) if self._section.HasValue(context) else None
        forces = self.panel_forces_n(float(self._pressure.Eval(context)[0]),
                                     x[: self._n], x[self._n:], self._lobes.Eval(context),
                                     section)
        output.SetFromVector(forces)
