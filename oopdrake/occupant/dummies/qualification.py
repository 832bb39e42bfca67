"""Part 572-style thorax pendulum test of a dummy model (force-deflection vs. corridor).

The dummy sits on a rigid-hydroelastic bench (no back support); a rigid probe on a prismatic
joint hits the sternum (HIII children, from the front) or the middle thoracic rib level
(lateral dummies, from the struck side) at the specified speed. Probe force = probe mass x
deceleration (as Part 572 specifies); deflection from the dummy's deflection channel(s).
Sources of the corridors: ``models/README.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from oopdrake.injury.constants import STANDARD_GRAVITY_MPS2 as G_MPS2
from oopdrake.injury.filters import cfc_filter
from oopdrake.occupant.dummies import add_dummy, get

#: Clearance between the probe face and the nominal chest surface at the start, m: the flesh
#: and jacket stand proud of the nominal surface, and a probe that starts inside them decelerates
#: from the first step (a spike of 1.0 kN on the 3yo, 2.0 kN on the 6yo). From this distance the
#: probe flies free for a few ms and the force rises from zero, as a pendulum's does.
GAP_M = 0.02


@dataclass(frozen=True)
class PendulumCorridor:
    """A thorax impact requirement: probe, speed and the force / deflection windows."""

    probe_mass_kg: float
    probe_diameter_m: float
    speed_mps: float
    channel: str  #: deflection channel compared with the corridor
    deflection_m: tuple[float, float] | None  #: (min, max) peak deflection, None = unsourced
    force_n: tuple[float, float] | None  #: (min, max) peak probe force, None = unsourced
    source: str
    #: Further deflection channels with their (min, max) peak, m (the other ribs the probe hits).
    other_deflections_m: tuple[tuple[str, tuple[float, float]], ...] = ()
    #: Posed joint angles, deg (the struck-side arm raised for a "without arm" test).
    posture_deg: tuple[tuple[str, float], ...] = ()
    #: The Hybrid III family's wording: "within this specified compression corridor, the peak
    #: force ... shall be" — the force window applies while the deflection is inside its
    #: window, not to the inertial spike at first contact. False: the peak of the whole trace.
    force_within_deflection_corridor: bool = False


CORRIDORS: dict[str, PendulumCorridor] = {
    "hiii_3yo": PendulumCorridor(1.70, 0.0762, 6.0, "sternum", (0.032, 0.038), (680.0, 810.0),
                                 "49 CFR 572.144(b) (Subpart P), probe 572.146(a)",
                                 force_within_deflection_corridor=True),
    "hiii_6yo": PendulumCorridor(2.86, 0.0762, 6.71, "sternum", (0.038, 0.046), (1150.0, 1380.0),
                                 "49 CFR 572.124(b) (Subpart N), probe 572.127(a)",
                                 force_within_deflection_corridor=True),
    # Thorax without arm: the probe (13.97 kg) at 4.3 m/s on the middle rib, the arm raised;
    # the corridor is on the probe's deceleration, 14-18 g, i.e. 1918-2466 N at 13.97 kg.
    "sid2s": PendulumCorridor(13.97, 0.1207, 4.3, "rib_middle", (0.039, 0.045),
                              (13.97 * 14 * G_MPS2, 13.97 * 18 * G_MPS2),
                              "49 CFR 572.196 (Subpart V), probe 572.200(a) / 572.137(a)",
                              (("rib_upper", (0.032, 0.040)), ("rib_lower", (0.035, 0.043))),
                              (("shoulder_flex_joint_l", -170.0),)),
    "human_50m": PendulumCorridor(23.4, 0.152, 4.3, "rib3", None, None,
                                  "lateral pendulum 23.4 kg (Viano 1989 style); no corridor "
                                  "asserted"),
}


#: Abdomen pendulum tests (the probe on the abdominal ribs), by dummy.
ABDOMEN_CORRIDORS: dict[str, PendulumCorridor] = {
    # Abdomen without arm: the probe (13.97 kg, Ø 76.2 mm) at 4.3 m/s centred on the upper
    # abdominal rib, the arm raised; probe deceleration 12-16 g (1644-2192 N at 13.97 kg).
    "sid2s": PendulumCorridor(13.97, 0.0762, 4.3, "abdomen_upper", (0.036, 0.047),
                              (13.97 * 12 * G_MPS2, 13.97 * 16 * G_MPS2),
                              "49 CFR 572.197 (Subpart V)",
                              (("abdomen_lower", (0.033, 0.044)),),
                              (("shoulder_flex_joint_l", -170.0),)),
}


@dataclass(frozen=True)
class PendulumResult:
    time_s: np.ndarray
    force_n: np.ndarray
    deflection_m: np.ndarray
    peak_force_n: float
    peak_deflection_m: float
    hysteresis: float  #: (loading - unloading area) / loading area of the F-D loop
    corridor: PendulumCorridor
    #: Peak deflection of each of ``corridor.other_deflections_m``'s channels, m.
    other_peak_deflections_m: dict[str, float] = field(default_factory=dict)

    @property
    def corridor_force_n(self) -> float:
        """The force the corridor judges, N: the peak while the deflection is inside its
        window where the regulation says so (NaN if it never is), else the overall peak."""
        window = self.corridor.deflection_m
        if not (self.corridor.force_within_deflection_corridor and window):
            return self.peak_force_n
        inside = (self.deflection_m >= window[0]) & (self.deflection_m <= window[1])
        return float(self.force_n[inside].max()) if inside.any() else float("nan")


def run_thorax_pendulum(
    name: str,
    time_step_s: float = 2e-4,
    duration_s: float = 0.04,
    corridor: PendulumCorridor | None = None,
) -> PendulumResult:
    """Simulate the thorax pendulum test of dummy ``name`` and return its F-D response."""
    from pydrake.geometry import (
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        Box,
        Cylinder,
        ProximityProperties,
    )
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
    from pydrake.multibody.tree import (
        FixedOffsetFrame,
        PrismaticJoint,
        SpatialInertia,
        UnitInertia,
    )
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from oopdrake.occupant.dummies.tables import TABLES
    from oopdrake.occupant.sensors import add_dummy_sensors

    cor = corridor or CORRIDORS[name]
    spec = get(name)
    table = TABLES[name]
    h = spec.sitting_height_m
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=time_step_s, discrete_contact_approximation="similar"),
        builder)
    posture = {joint: np.radians(deg) for joint, deg in cor.posture_deg}
    model = add_dummy(plant, Parser(plant), name, posture_rad=posture)
    for joint, angle in posture.items():
        plant.GetJointByName(joint, model).set_default_angle(angle)

    def rigid(mu: float) -> ProximityProperties:
        props = ProximityProperties()
        AddRigidHydroelasticProperties(0.01, props)
        AddContactMaterial(0.2, None, CoulombFriction(mu, mu), props)
        props.AddProperty("material", "relaxation_time", 0.002)
        return props

    # Bench: top at z = 0 under pelvis and thighs; the pelvis (H-point) starts at z0.
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0.0, 0.0, -0.25]),
                                    Box(0.8 * h, 1.0, 0.5), "bench", rigid(0.3))
    z0 = 0.08 * h + 0.002
    z_hit = z0 + next(c.z_frac for c in table.channels if c.channel == cor.channel) * h
    length, radius, gap = 0.1, 0.5 * cor.probe_diameter_m, GAP_M
    if spec.deflection_axis == "lateral":  # left side, moving towards -y
        surface = np.array([0.0, 0.5 * table.chest_width_m, z_hit])
        R = RotationMatrix.MakeXRotation(np.pi / 2)  # probe z axis -> world -y
    else:  # front, moving towards -x
        surface = np.array([0.5 * table.chest_depth_m, 0.0, z_hit])
        R = RotationMatrix.MakeYRotation(-np.pi / 2)  # probe z axis -> world -x
    direction = R.matrix()[:, 2]
    start = surface - direction * (gap + 0.5 * length)
    probe_instance = plant.AddModelInstance("probe")
    probe = plant.AddRigidBody(
        "probe", probe_instance,
        SpatialInertia(cor.probe_mass_kg, np.zeros(3),
                       UnitInertia.SolidCylinder(radius, length, [0.0, 0.0, 1.0])))
    rail = plant.AddFrame(FixedOffsetFrame("probe_rail", plant.world_frame(),
                                           RigidTransform(R, start)))
    slide = plant.AddJoint(PrismaticJoint("probe_slide", rail, probe.body_frame(), [0, 0, 1]))
    plant.RegisterCollisionGeometry(probe, RigidTransform(), Cylinder(radius, length), "face",
                                    rigid(0.3))
    plant.Finalize()
    sensors = add_dummy_sensors(builder, plant, spec, model)
    probe_log = LogVectorOutput(plant.get_state_output_port(probe_instance), builder,
                                time_step_s)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    pc = plant.GetMyContextFromRoot(ctx)
    plant.SetFreeBodyPose(pc, plant.GetBodyByName("pelvis", model), RigidTransform([0, 0, z0]))
    slide.set_translation_rate(pc, cor.speed_mps)
    Simulator(diagram, ctx).AdvanceTo(duration_s + gap / cor.speed_mps)
    log = probe_log.FindLog(ctx)
    t, keep = np.unique(log.sample_times(), return_index=True)  # drop repeated t = 0
    v = log.data()[1][keep]
    force = cfc_filter(-cor.probe_mass_kg * np.gradient(v, t), time_step_s, 180)
    _, data = sensors.data(ctx)
    d = data[f"{cor.channel}_deflection_m"][keep]
    i_peak = int(np.argmax(d))
    load = float(np.trapezoid(force[: i_peak + 1], d[: i_peak + 1]))
    unload = float(-np.trapezoid(force[i_peak:], d[i_peak:]))
    hysteresis = (load - unload) / load if load > 0 else float("nan")
    others = {ch: float(data[f"{ch}_deflection_m"][keep].max())
              for ch, _ in cor.other_deflections_m}
    return PendulumResult(t, force, d, float(force.max()), float(d.max()), hysteresis, cor,
                          others)
