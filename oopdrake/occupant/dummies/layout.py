"""Turn a :class:`DummyTable` into links, joints and geometry (plain data, no Drake).

Used by ``tools/make_dummies.py`` to write the SDF files and by the registry for the body
lists of each segment (mass tests). Positions are in the model (pelvis/H-point) frame, x
forward, y left, z up; every link frame is parallel to the model frame and sits at the link's
centre of mass. Inertias are solid-ellipsoid values about the CoM (I_xx = m (b^2 + c^2) / 5,
...) of each segment's envelope; see ``models/README.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from oopdrake.injury.constants import STANDARD_GRAVITY_MPS2 as G_MPS2
from oopdrake.occupant.dummies.tables import LINK_INERTIA_KGM2, LINK_MASS_KG, DummyTable

Vec3 = tuple[float, float, float]


#: Range of motion of each of the two neck joints in series per axis, rad (assumption: ±0.9
#: flexion/extension and ±0.7 lateral each, ±103° / ±80° for the neck).
NECK_RANGE_FLEXION_RAD = 0.9
NECK_RANGE_LATERAL_RAD = 0.7
#: Past its range a neck joint meets an elastic end stop, not a rigid one: the rubber of a
#: Hybrid III neck stiffens, it does not bottom out. Stop stiffness = this × the joint's spring
#: (assumption: a stop that takes a violent head swing, ~30 rad/s, within ~0.3 rad), damping
#: ratio with the head inertia (assumption, as the neck spring's 0.3).
NECK_STOP_STIFFNESS_FACTOR = 20.0
NECK_STOP_DAMPING_RATIO = 0.3
#: The rigid joint limit is a backstop this far past the range (rad).
NECK_STOP_TRAVEL_RAD = 0.6
#: Depth into a neck stop over which its damping grows to the full value, rad (assumption:
#: small against the ~0.2–0.3 rad a violent swing takes to stop).
NECK_STOP_DAMPING_RAMP_RAD = 0.05
#: A deflection channel bottoms out at its deflection limit (rib_max_deflection_m) on an
#: elastic stop, not a rigid one: a rigid joint limit stopped the HIII 3yo's sternum, arriving
#: at 12.7 m/s in the study's sealed A = 9, 14 cm run, within one step, and the jolt through
#: the spine put a one-sample spike in the neck load cells whose filtered peak followed the
#: step (upper-neck tension 728 / 872 / 972 / 1037 N at 1e-4 / 5e-5 / 2.5e-5 / 1.25e-5 s).
#: Stop stiffness = this × the channel's spring (assumption: the sternum assembly on the
#: spine box's bumper, 0.15 kg at 12.7 m/s stopped within ~5 mm: ω = v / 5 mm, k = m·ω² ≈ 60 ×
#: its 15 kN/m spring), damping ratio with the channel's mass (as the neck stop's 0.3).
RIB_STOP_STIFFNESS_FACTOR = 60.0
RIB_STOP_DAMPING_RATIO = 0.3
#: The damping of a rib stop grows over its first this much, m (assumption: about half the
#: ~5 mm it takes to stop the fastest sternum, as a Hunt–Crossley bumper's damping grows with
#: its compression).
RIB_STOP_DAMPING_RAMP_M = 0.002
#: The rigid joint limit of a deflection channel is a backstop this far past its stop, m.
RIB_STOP_TRAVEL_M = 0.02


@dataclass(frozen=True)
class Geom:
    """A collision + visual shape on a link (pose relative to the link frame)."""

    name: str
    shape: str  # "ellipsoid" (size = radii) or "capsule" (size = radius, length, 0)
    size: Vec3
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    modulus_pa: float = 5e5

    @property
    def resolution_hint_m(self) -> float:
        """Coarse hydroelastic mesh (speed): the smallest radius, at least 10 mm."""
        smallest = min(self.size[:3]) if self.shape == "ellipsoid" else self.size[0]
        return round(max(0.010, smallest), 4)


@dataclass(frozen=True)
class Link:
    name: str
    mass_kg: float
    com: Vec3
    inertia: Vec3  # principal moments about the CoM, link axes = model axes
    geoms: tuple[Geom, ...] = ()


@dataclass(frozen=True)
class JointSpec:
    name: str
    kind: str  # "revolute" or "prismatic"
    parent: str
    child: str
    xyz: Vec3  # joint origin in the model frame
    axis: Vec3
    lower: float
    upper: float
    damping: float
    stiffness: float = 0.0  # revolute: SDF spring_stiffness; prismatic: PrismaticSpring
    #: Elastic end stop (oopdrake.occupant.joint_stops): range of motion ±range_rad (0 = none), past
    #: which a stop of the given stiffness and damping pushes back; lower/upper are then only
    #: the hard backstop behind it.
    stop_range_rad: float = 0.0
    stop_stiffness_nm_per_rad: float = 0.0
    stop_damping_nms_per_rad: float = 0.0
    #: Depth into the stop over which its damping grows to the full value (rad or m).
    stop_damping_ramp: float = NECK_STOP_DAMPING_RAMP_RAD


@dataclass(frozen=True)
class Layout:
    table: DummyTable
    links: tuple[Link, ...]
    joints: tuple[JointSpec, ...]
    segments: dict[str, tuple[tuple[str, ...], float]] = field(default_factory=dict)
    #: Viscoelastic rib arms (node link, rib link, spring k1 N/m): a bushing from the node to
    #: the rib, the node sliding on the rib's axis through a dashpot (its joint's damping).
    maxwell_arms: tuple[tuple[str, str, float], ...] = ()


def ellipsoid_inertia(mass_kg: float, radii: Vec3) -> Vec3:
    """Principal moments of a solid ellipsoid with semi-axes ``radii``."""
    a, b, c = radii
    return (mass_kg * (b * b + c * c) / 5, mass_kg * (a * a + c * c) / 5,
            mass_kg * (a * a + b * b) / 5)


def _r(v: Vec3) -> Vec3:
    return (round(v[0], 5), round(v[1], 5), round(v[2], 5))


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def make_layout(t: DummyTable) -> Layout:
    """Build the articulated rigid-body layout of one dummy."""
    h = t.sitting_height_m
    depth, width = t.chest_depth_m, t.chest_width_m
    dmax = t.rib_max_deflection_m
    links: list[Link] = []
    joints: list[JointSpec] = []
    arms: list[tuple[str, str, float]] = []

    def add_link(name: str, mass: float, com: Vec3, inertia: Vec3, geoms: list[Geom]) -> None:
        """Add a link; geometry poses are given in the model frame and made link-relative."""
        rel = tuple(
            Geom(g.name, g.shape, g.size, _r(_sub(g.xyz, com)), g.rpy, g.modulus_pa)
            for g in geoms
        )
        links.append(Link(name, round(mass, 6), _r(com), inertia, rel))

    def add_virtual(name: str, at: Vec3) -> None:
        i = LINK_INERTIA_KGM2
        links.append(Link(name, LINK_MASS_KG, _r(at), (i, i, i), ()))

    # ---------------- pelvis and lumbar spine -----------------
    pelvis_r = (0.11 * h, 0.47 * width, 0.07 * h)
    pelvis_c = (-0.02 * h, 0.0, -0.08 * h + pelvis_r[2])
    add_link("pelvis", t.pelvis_kg, pelvis_c, ellipsoid_inertia(t.pelvis_kg, pelvis_r),
             [Geom("pelvis_flesh", "ellipsoid", pelvis_r, pelvis_c, modulus_pa=t.flesh_modulus_pa)])
    lateral = t.thorax_kind == "lateral"
    has_abdomen_ribs = any(c.channel.startswith("abdomen") for c in t.channels)
    abd_half_width = (0.5 * width - dmax - 0.005) if has_abdomen_ribs else 0.45 * width
    abd_r = (0.42 * depth, max(0.02, abd_half_width), 0.07 * h)
    abd_c = (0.0, 0.0, 0.15 * h)
    lum_com = (-0.01 * h, 0.0, 0.15 * h)
    add_link("lumbar_spine", t.lumbar_spine_kg, lum_com,
             ellipsoid_inertia(t.lumbar_spine_kg, (0.42 * depth, 0.45 * width, 0.07 * h)),
             [Geom("abdomen_flesh", "ellipsoid", abd_r, abd_c, modulus_pa=t.flesh_modulus_pa)])
    lum_lo = (-0.03 * h, 0.0, 0.08 * h)
    lum_hi = (-0.03 * h, 0.0, 0.22 * h)
    add_virtual("lumbar_lower_link", lum_lo)
    add_virtual("lumbar_upper_link", lum_hi)

    # ---------------- thorax -----------------
    chest_c = (0.0, 0.0, 0.38 * h)
    chest_env = (0.5 * depth, 0.5 * width, 0.14 * h)
    geoms: list[Geom] = []
    if lateral:
        core_r = (0.5 * depth, max(0.02, 0.5 * width - dmax - 0.005), 0.14 * h)
        geoms.append(Geom("chest_core", "ellipsoid", core_r, chest_c,
                          modulus_pa=t.flesh_modulus_pa))
    else:
        back, front = -0.5 * depth, 0.5 * depth - dmax - 0.005
        core_r = (0.5 * (front - back), 0.5 * width, 0.14 * h)
        core_c = (0.5 * (front + back), 0.0, chest_c[2])
        geoms.append(Geom("chest_core", "ellipsoid", core_r, core_c, modulus_pa=t.flesh_modulus_pa))
    shoulder_r = (0.3 * depth, 0.5 * width, 0.04 * h)
    shoulder_c = (-0.1 * depth, 0.0, 0.515 * h)
    geoms.append(Geom("shoulder_girdle", "ellipsoid", shoulder_r, shoulder_c,
                      modulus_pa=t.flesh_modulus_pa))
    thor_com = (-0.01 * h, 0.0, 0.38 * h)
    add_link("thoracic_spine", t.upper_torso_core_kg, thor_com,
             ellipsoid_inertia(t.upper_torso_core_kg, chest_env), geoms)

    # Ribs / sternum on prismatic joints from the thoracic spine.
    zs = sorted(c.z_frac for c in t.channels)
    spacing = min((b - a for a, b in zip(zs, zs[1:], strict=False)), default=0.2) * h
    for ch in t.channels:
        z = ch.z_frac * h
        if lateral:
            ry = 0.22 * width
            rr = (0.42 * depth, ry, 0.55 * spacing)
            yc = 0.5 * width - ry
            com = (0.0, 0.0, z)
            rib_geoms = [
                Geom(f"{ch.channel}_left", "ellipsoid", rr, (0.0, yc, z),
                     modulus_pa=t.rib_flesh_modulus_pa),
                Geom(f"{ch.channel}_right", "ellipsoid", rr, (0.0, -yc, z),
                     modulus_pa=t.rib_flesh_modulus_pa),
            ]
            inertia = ellipsoid_inertia(ch.mass_kg, (0.5 * depth, 0.5 * width, 0.5 * spacing))
            axis: Vec3 = (0.0, -1.0, 0.0)  # left -> right: inward for a left-side blow
            lower, upper = -dmax - RIB_STOP_TRAVEL_M, dmax + RIB_STOP_TRAVEL_M
        else:
            rr = (0.3 * depth, 0.35 * width, 0.11 * h)
            com = (0.5 * depth - rr[0], 0.0, z)
            rib_geoms = [Geom(f"{ch.channel}_flesh", "ellipsoid", rr, com,
                              modulus_pa=t.rib_flesh_modulus_pa)]
            inertia = ellipsoid_inertia(ch.mass_kg, rr)
            axis = (-1.0, 0.0, 0.0)  # front -> back: inward for a frontal blow
            lower, upper = -0.01, dmax + RIB_STOP_TRAVEL_M
        add_link(ch.channel, ch.mass_kg, com, inertia, rib_geoms)
        k_stop = RIB_STOP_STIFFNESS_FACTOR * ch.stiffness(t)
        c_stop = round(2 * RIB_STOP_DAMPING_RATIO * math.sqrt(k_stop * ch.mass_kg), 4)
        joints.append(JointSpec(f"{ch.channel}_joint", "prismatic", "thoracic_spine", ch.channel,
                                _r(com), axis, lower, upper, t.rib_damping_ns_per_m,
                                ch.stiffness(t), dmax, k_stop, c_stop,
                                RIB_STOP_DAMPING_RAMP_M))
        if t.rib_viscoelastic_stiffness_n_per_m > 0.0:
            # The damping material's Maxwell arm: a light node on the rib's axis, from the
            # spine through the dashpot k1·τ, tied to the rib by the spring k1.
            node = f"{ch.channel}_damping_node"
            add_virtual(node, com)
            k1 = t.rib_viscoelastic_stiffness_n_per_m
            joints.append(JointSpec(f"{ch.channel}_damping_joint", "prismatic", "thoracic_spine",
                                    node, _r(com), axis, lower, upper,
                                    k1 * t.rib_viscoelastic_relaxation_s))
            arms.append((node, ch.channel, k1))

    # ---------------- neck and head -----------------
    hr = t.head_radii_m
    head_c = (0.01 * h, 0.0, 0.9 * h - hr[2])
    upper_neck = (0.0, 0.0, head_c[2] - 0.55 * hr[2])
    lower_neck = (-0.01 * h, 0.0, 0.56 * h)
    add_link("head", t.head_kg, head_c, ellipsoid_inertia(t.head_kg, hr),
             [Geom("head_skin", "ellipsoid", hr, head_c, modulus_pa=t.head_modulus_pa)])
    neck_len = upper_neck[2] - lower_neck[2]
    neck_r = 0.05 * h
    neck_c = (0.5 * (upper_neck[0] + lower_neck[0]), 0.0, 0.5 * (upper_neck[2] + lower_neck[2]))
    neck_mass = t.neck_kg - 2 * LINK_MASS_KG
    add_link("neck", neck_mass, neck_c,
             ellipsoid_inertia(neck_mass, (neck_r, neck_r, 0.5 * neck_len)),
             [Geom("neck_flesh", "capsule", (neck_r, max(0.005, neck_len - 2 * neck_r), 0.0),
                   neck_c, modulus_pa=t.flesh_modulus_pa)])
    add_virtual("lower_neck_link", lower_neck)
    add_virtual("upper_neck_link", upper_neck)

    # ---------------- arms and legs -----------------
    l_ua, r_ua = 0.33 * h, 0.04 * h
    l_la, r_la = 0.43 * h, 0.032 * h
    l_ul = t.upper_leg_length_m if t.upper_leg_length_m is not None else 0.50 * h
    r_ul = 0.075 * h
    l_ll, r_ll = 0.55 * h, 0.05 * h
    ys = 0.5 * width + r_ua + 0.005
    yh = 0.45 * pelvis_r[1]
    pitch_x = (0.0, math.pi / 2, 0.0)  # capsule axis (z) -> model x
    for side, sgn in (("l", 1.0), ("r", -1.0)):
        sh = (-0.01 * h, sgn * ys, 0.50 * h)
        el = (sh[0], sh[1], sh[2] - l_ua)
        ua_m = t.upper_arm_kg - LINK_MASS_KG
        ua_c = (sh[0], sh[1], sh[2] - 0.5 * l_ua)
        add_virtual(f"shoulder_link_{side}", sh)
        add_link(f"upper_arm_{side}", ua_m, ua_c,
                 ellipsoid_inertia(ua_m, (r_ua, r_ua, 0.5 * l_ua)),
                 [Geom(f"upper_arm_{side}_flesh", "capsule", (r_ua, l_ua - 2 * r_ua, 0.0), ua_c,
                       modulus_pa=t.flesh_modulus_pa)])
        la_c = (el[0] + 0.45 * l_la, el[1], el[2])
        add_link(f"lower_arm_{side}", t.lower_arm_kg, la_c,
                 ellipsoid_inertia(t.lower_arm_kg, (0.5 * l_la, r_la, r_la)),
                 [Geom(f"lower_arm_{side}_flesh", "capsule", (r_la, l_la - 2 * r_la, 0.0),
                       (el[0] + 0.5 * l_la, el[1], el[2]), pitch_x, t.flesh_modulus_pa)])
        hip = (0.0, sgn * yh, 0.0)
        kn = (l_ul, sgn * yh, 0.0)
        ul_m = t.upper_leg_kg - LINK_MASS_KG
        ul_c = (0.45 * l_ul, sgn * yh, 0.0)
        add_virtual(f"hip_link_{side}", hip)
        add_link(f"upper_leg_{side}", ul_m, ul_c,
                 ellipsoid_inertia(ul_m, (0.5 * l_ul, r_ul, r_ul)),
                 [Geom(f"upper_leg_{side}_flesh", "capsule", (r_ul, l_ul - 2 * r_ul, 0.0),
                       (0.5 * l_ul, sgn * yh, 0.0), pitch_x, t.flesh_modulus_pa)])
        ll_c = (kn[0], kn[1], -0.45 * l_ll)
        add_link(f"lower_leg_{side}", t.lower_leg_kg, ll_c,
                 ellipsoid_inertia(t.lower_leg_kg, (r_ll, r_ll, 0.5 * l_ll)),
                 [Geom(f"lower_leg_{side}_flesh", "capsule", (r_ll, l_ll - 2 * r_ll, 0.0),
                       (kn[0], kn[1], -0.5 * l_ll), modulus_pa=t.flesh_modulus_pa)])

        def limb(name: str, parent: str, child: str, at: Vec3, axis: Vec3, lo: float, hi: float,
                 m_distal: float, l_ref: float) -> None:
            k = 8.0 * G_MPS2 * m_distal * l_ref
            inertia = m_distal * l_ref * l_ref / 3.0
            c = 2 * 0.7 * math.sqrt(k * inertia)
            joints.append(JointSpec(name, "revolute", parent, child, _r(at), axis, lo, hi,
                                    round(c, 5), round(k, 4)))

        m_arm = t.upper_arm_kg + t.lower_arm_kg
        m_leg = t.upper_leg_kg + t.lower_leg_kg
        limb(f"shoulder_flex_joint_{side}", "thoracic_spine", f"shoulder_link_{side}", sh,
             (0, 1, 0), -3.1, 1.0, m_arm, l_ua)
        limb(f"shoulder_abd_joint_{side}", f"shoulder_link_{side}", f"upper_arm_{side}", sh,
             (1, 0, 0), -2.0, 2.0, m_arm, l_ua)
        limb(f"elbow_joint_{side}", f"upper_arm_{side}", f"lower_arm_{side}", el, (0, 1, 0),
             -1.3, 1.6, t.lower_arm_kg, l_la)
        limb(f"hip_flex_joint_{side}", "pelvis", f"hip_link_{side}", hip, (0, 1, 0), -0.9, 1.9,
             m_leg, l_ul)
        limb(f"hip_abd_joint_{side}", f"hip_link_{side}", f"upper_leg_{side}", hip, (1, 0, 0),
             -0.7, 0.7, m_leg, l_ul)
        limb(f"knee_joint_{side}", f"upper_leg_{side}", f"lower_leg_{side}", kn, (0, 1, 0),
             -1.5, 1.4, t.lower_leg_kg, l_ll)

    # Spine and neck joints: stiffness per joint, two joints in series per axis.
    m_above_lumbar = t.upper_torso_kg + t.head_kg + t.neck_kg + 2 * (
        t.upper_arm_kg + t.lower_arm_kg)
    i_lumbar = m_above_lumbar * (0.3 * h) ** 2
    k_lum = 2 * t.lumbar_nm_per_rad
    c_lum = round(2 * 0.5 * math.sqrt(k_lum * i_lumbar), 4)
    i_head = t.head_kg * (head_c[2] - lower_neck[2]) ** 2
    k_neck = 2 * t.neck_flexion_nm_per_rad
    c_neck = round(2 * 0.3 * math.sqrt(k_neck * i_head), 5)

    def neck(name: str, parent: str, child: str, at: Vec3, axis: Vec3, rom: float) -> JointSpec:
        """A neck joint: spring over its range of motion, elastic end stop past it."""
        k_stop = NECK_STOP_STIFFNESS_FACTOR * k_neck
        c_stop = round(2 * NECK_STOP_DAMPING_RATIO * math.sqrt(k_stop * i_head), 5)
        back = rom + NECK_STOP_TRAVEL_RAD
        return JointSpec(name, "revolute", parent, child, _r(at), axis, -back, back, c_neck,
                         k_neck, rom, k_stop, c_stop)
    joints += [
        JointSpec("lumbar_lower_flex_joint", "revolute", "pelvis", "lumbar_lower_link",
                  _r(lum_lo), (0, 1, 0), -0.6, 0.6, c_lum, k_lum),
        JointSpec("lumbar_lower_lat_joint", "revolute", "lumbar_lower_link", "lumbar_spine",
                  _r(lum_lo), (1, 0, 0), -0.5, 0.5, c_lum, k_lum),
        JointSpec("lumbar_upper_flex_joint", "revolute", "lumbar_spine", "lumbar_upper_link",
                  _r(lum_hi), (0, 1, 0), -0.6, 0.6, c_lum, k_lum),
        JointSpec("lumbar_upper_lat_joint", "revolute", "lumbar_upper_link", "thoracic_spine",
                  _r(lum_hi), (1, 0, 0), -0.5, 0.5, c_lum, k_lum),
        neck("lower_neck_joint", "thoracic_spine", "lower_neck_link", lower_neck, (0, 1, 0),
             NECK_RANGE_FLEXION_RAD),
        neck("lower_neck_lat_joint", "lower_neck_link", "neck", lower_neck, (1, 0, 0),
             NECK_RANGE_LATERAL_RAD),
        neck("upper_neck_lat_joint", "neck", "upper_neck_link", upper_neck, (1, 0, 0),
             NECK_RANGE_LATERAL_RAD),
        neck("upper_neck_joint", "upper_neck_link", "head", upper_neck, (0, 1, 0),
             NECK_RANGE_FLEXION_RAD),
    ]

    ribs = tuple(c.channel for c in t.channels)
    segs: dict[str, tuple[tuple[str, ...], float]] = {
        "head": (("head",), t.head_kg),
        "neck": (("neck", "lower_neck_link", "upper_neck_link"), t.neck_kg),
        "upper_torso": (("thoracic_spine", "lumbar_upper_link", *ribs,
                         *(node for node, _, _ in arms)), t.upper_torso_kg),
        "lower_torso": (("lumbar_spine", "lumbar_lower_link", "pelvis"), t.lower_torso_kg),
    }
    if t.torso_published_combined:
        up, lo = segs.pop("upper_torso"), segs.pop("lower_torso")
        segs["torso"] = (up[0] + lo[0], up[1] + lo[1])
    for side in ("l", "r"):
        segs[f"upper_arm_{side}"] = ((f"upper_arm_{side}", f"shoulder_link_{side}"),
                                     t.upper_arm_kg)
        segs[f"lower_arm_{side}"] = ((f"lower_arm_{side}",), t.lower_arm_kg)
        segs[f"upper_leg_{side}"] = ((f"upper_leg_{side}", f"hip_link_{side}"), t.upper_leg_kg)
        segs[f"lower_leg_{side}"] = ((f"lower_leg_{side}",), t.lower_leg_kg)
    return Layout(t, tuple(links), tuple(joints), segs, tuple(arms))
