"""The one reviewed table of dummy numbers: masses, dimensions, joints, thorax, flesh.

Every number here has its source in ``models/README.md`` (dummies section). The SDF files in
``models/sdf`` are generated from this table by ``tools/make_dummies.py``; ``add_dummy`` reads
the prismatic rib/sternum spring rates from here as well, so the SDF and the force elements can
never disagree.

Conventions: model frame = pelvis frame, origin at the H-point, x forward, y left, z up (Drake's
usual right-handed frame); the zero configuration is the seated posture (thighs forward, lower
legs down, upper arms down, forearms forward). Lengths in metres, masses in kilograms.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Mass of each intermediate (virtual) link of a revolute chain, booked against its segment.
LINK_MASS_KG = 0.001
#: Principal moment of inertia of an intermediate link (assumption: tiny but non-zero).
LINK_INERTIA_KGM2 = 1e-6


@dataclass(frozen=True)
class ThoraxChannel:
    """One deflection channel: a rib band (lateral) or the sternum (anterior-posterior)."""

    channel: str  #: channel name, e.g. "rib_upper", "sternum", "rib4"
    z_frac: float  #: height of the rib level above the H-point, as a fraction of sitting height
    mass_kg: float  #: moving (rib/sternum + its flesh) mass, booked against the upper torso
    #: This channel's spring rate, N/m, where it differs from the dummy's rib_stiffness_n_per_m.
    stiffness_n_per_m: float | None = None

    def stiffness(self, table: DummyTable) -> float:
        """The channel's spring rate, N/m."""
        return table.rib_stiffness_n_per_m if self.stiffness_n_per_m is None else (
            self.stiffness_n_per_m)


@dataclass(frozen=True)
class DummyTable:
    """All the numbers of one dummy model."""

    name: str
    title: str
    sitting_height_m: float
    total_mass_kg: float
    # Segment masses (one side for paired segments), kg.
    head_kg: float
    neck_kg: float
    upper_torso_kg: float
    lower_torso_kg: float
    upper_arm_kg: float
    lower_arm_kg: float  # forearm + hand
    upper_leg_kg: float
    lower_leg_kg: float  # lower leg + foot
    lumbar_spine_kg: float  # part of the lower torso
    # Head ellipsoid semi-axes (x depth, y breadth, z height), m.
    head_radii_m: tuple[float, float, float]
    # Thorax.
    thorax_kind: str  # "sternum" (anterior-posterior) or "lateral"
    chest_depth_m: float
    chest_width_m: float
    channels: tuple[ThoraxChannel, ...]
    rib_stiffness_n_per_m: float  # per channel
    rib_damping_ns_per_m: float  # per channel
    rib_max_deflection_m: float  # joint limit (inward); lateral bands are symmetric
    rib_flesh_modulus_pa: float
    # Joints: total neck flexion stiffness (upper and lower joint in series), lumbar stiffness.
    neck_flexion_nm_per_rad: float
    lumbar_nm_per_rad: float
    # Flesh.
    flesh_modulus_pa: float = 5.0e5
    head_modulus_pa: float = 2.0e6
    friction: float = 0.5
    hunt_crossley_s_per_m: float = 2.0
    relaxation_time_s: float = 0.002
    default_struck_side: str = "left"
    iso_code: str = ""
    #: True when the source publishes one torso mass (upper + lower split is an assumption).
    torso_published_combined: bool = False
    #: Hip-pivot-to-knee-pivot length, m; None: 0.50 × sitting height (the adult proportion).
    upper_leg_length_m: float | None = None
    #: Viscoelastic rib damping material (a Maxwell arm, spring k1 in series with a dashpot
    #: k1·τ, beside the rib spring and damper; built into the SDF by
    #: oopdrake.occupant.dummies.layout.make_layout): k1 N/m per channel (0 = none) and its
    #: relaxation time τ, s.
    rib_viscoelastic_stiffness_n_per_m: float = 0.0
    rib_viscoelastic_relaxation_s: float = 0.0

    @property
    def upper_torso_core_kg(self) -> float:
        """Thoracic spine body mass: upper torso less ribs and the upper lumbar link."""
        ribs = sum(c.mass_kg for c in self.channels)
        nodes = len(self.channels) if self.rib_viscoelastic_stiffness_n_per_m > 0.0 else 0
        return self.upper_torso_kg - ribs - (1 + nodes) * LINK_MASS_KG

    @property
    def pelvis_kg(self) -> float:
        """Pelvis body mass: lower torso less lumbar spine and the lower lumbar link."""
        return self.lower_torso_kg - self.lumbar_spine_kg - LINK_MASS_KG


# --- HIII 3-year-old (49 CFR 572 Subpart P); masses: NHTSA physical data, docs/study.md section 9.
# Torso 6.541 kg (with jacket) is split upper/lower in the HIII 6yo ratio 5.557 : 6.237.
_T3 = 6.541
HIII_3YO = DummyTable(
    name="hiii_3yo",
    title="Hybrid III 3-year-old child",
    sitting_height_m=0.546,
    total_mass_kg=15.46,
    head_kg=2.685,
    neck_kg=0.748,
    upper_torso_kg=round(_T3 * 5.557 / (5.557 + 6.237), 4),
    lower_torso_kg=round(_T3 * 6.237 / (5.557 + 6.237), 4),
    upper_arm_kg=0.422,
    lower_arm_kg=0.476,
    upper_leg_kg=0.966,
    lower_leg_kg=0.880,
    lumbar_spine_kg=0.25,
    head_radii_m=(0.085, 0.068, 0.092),
    thorax_kind="sternum",
    chest_depth_m=0.117,
    chest_width_m=0.20,
    channels=(ThoraxChannel("sternum", 0.38, 0.15),),
    rib_stiffness_n_per_m=1.5e4,
    rib_damping_ns_per_m=10.0,
    rib_max_deflection_m=0.050,
    rib_flesh_modulus_pa=1.0e6,
    neck_flexion_nm_per_rad=15.0,
    lumbar_nm_per_rad=60.0,
    default_struck_side="front",
    iso_code="Y6",
    torso_published_combined=True,
    # NHTSA HIII 3yo physical data: buttock-knee 295 mm - hip pivot from the back line 62 mm
    # - knee pivot behind the knee front ~30 mm (assumption: half the knee depth).
    upper_leg_length_m=0.203,
    rib_viscoelastic_stiffness_n_per_m=3.0e4,
    rib_viscoelastic_relaxation_s=0.004,
)

# --- HIII 6-year-old (49 CFR 572 Subpart N); masses: NHTSA physical data, docs/study.md section 9.
HIII_6YO = DummyTable(
    name="hiii_6yo",
    title="Hybrid III 6-year-old child",
    sitting_height_m=0.635,
    total_mass_kg=23.41,
    head_kg=3.475,
    neck_kg=0.544,
    upper_torso_kg=5.557,
    lower_torso_kg=6.237,
    upper_arm_kg=0.476,
    lower_arm_kg=0.621,
    upper_leg_kg=1.452,
    lower_leg_kg=1.247,
    lumbar_spine_kg=0.35,
    head_radii_m=(0.090, 0.070, 0.098),
    thorax_kind="sternum",
    chest_depth_m=0.143,
    chest_width_m=0.23,
    channels=(ThoraxChannel("sternum", 0.38, 0.20),),
    rib_stiffness_n_per_m=2.0e4,
    rib_damping_ns_per_m=15.0,
    rib_max_deflection_m=0.060,
    rib_flesh_modulus_pa=1.0e6,
    neck_flexion_nm_per_rad=20.0,
    lumbar_nm_per_rad=90.0,
    default_struck_side="front",
    iso_code="Y7",
    rib_viscoelastic_stiffness_n_per_m=4.5e4,
    rib_viscoelastic_relaxation_s=0.004,
)

# --- SID-IIs (49 CFR 572 Subpart V), 5th percentile female side impact dummy.
# Total 44.5 kg (docs/study.md section 9: 44-45 kg; assumption within that range). Head, neck and
# limbs from the HIII 5th female NHTSA segment table (SID-IIs uses HIII-5F-derived head and
# limbs); the torso is the remainder, split upper/lower 55 : 45 (assumption).
_S2_TORSO = 44.5 - 3.733 - 0.907 - 2 * (1.18 + 1.18 + 3.13 + 4.06)
SID2S = DummyTable(
    name="sid2s",
    title="SID-IIs 5th percentile female side impact dummy",
    sitting_height_m=0.787,
    total_mass_kg=44.5,
    head_kg=3.733,
    neck_kg=0.907,
    upper_torso_kg=round(0.55 * _S2_TORSO, 4),
    lower_torso_kg=round(0.45 * _S2_TORSO, 4),
    upper_arm_kg=1.18,
    lower_arm_kg=1.18,
    upper_leg_kg=3.13,
    lower_leg_kg=4.06,
    lumbar_spine_kg=0.6,
    head_radii_m=(0.092, 0.072, 0.103),
    thorax_kind="lateral",
    chest_depth_m=0.20,
    chest_width_m=2 * 0.138,
    channels=(
        ThoraxChannel("rib_upper", 0.44, 0.30),
        ThoraxChannel("rib_middle", 0.395, 0.30),
        ThoraxChannel("rib_lower", 0.35, 0.30),
        # 49 CFR 572.197 (abdomen without arm) fits 23 kN/m, stiffer than the thoracic ribs'
        # 17 kN/m fitted to 572.196 (models/README.md, pendulum table).
        ThoraxChannel("abdomen_upper", 0.29, 0.25, stiffness_n_per_m=2.3e4),
        ThoraxChannel("abdomen_lower", 0.245, 0.25, stiffness_n_per_m=2.3e4),
    ),
    rib_stiffness_n_per_m=1.7e4,
    rib_damping_ns_per_m=15.0,
    rib_max_deflection_m=0.065,
    rib_flesh_modulus_pa=6.0e5,
    neck_flexion_nm_per_rad=40.0,
    lumbar_nm_per_rad=200.0,
    iso_code="S2",
)

# --- 50th percentile male human (Heidelberg occupant), 78.15 kg (docs/study.md section 9).
# Segment split: HIII 50th male segment weights, NHTSA HIII 50th physical-data page (lb):
# head 10.0, neck 3.4, upper torso 37.9, lower torso 50.8, upper arm 4.4, lower arm + hand
# 5.0, upper leg 13.2, lower leg + foot 12.4 (each side); sum 172.1 lb, scaled to 78.15 kg.
_LB = 0.45359237
_H50_LB = dict(
    head=10.0, neck=3.4, ut=37.9, lt=50.8, ua=4.4, la=5.0, ul=13.2, ll=12.4
)
_H50_SUM = (
    _H50_LB["head"] + _H50_LB["neck"] + _H50_LB["ut"] + _H50_LB["lt"]
    + 2 * (_H50_LB["ua"] + _H50_LB["la"] + _H50_LB["ul"] + _H50_LB["ll"])
)
_H50_SCALE = 78.15 / (_H50_SUM * _LB)


def _h50(key: str) -> float:
    return round(_H50_LB[key] * _LB * _H50_SCALE, 4)


HUMAN_50M = DummyTable(
    name="human_50m",
    title="50th percentile male human (Heidelberg occupant)",
    sitting_height_m=0.884,
    total_mass_kg=78.15,
    head_kg=_h50("head"),
    neck_kg=_h50("neck"),
    upper_torso_kg=_h50("ut"),
    lower_torso_kg=_h50("lt"),
    upper_arm_kg=_h50("ua"),
    lower_arm_kg=_h50("la"),
    upper_leg_kg=_h50("ul"),
    lower_leg_kg=_h50("ll"),
    lumbar_spine_kg=1.5,
    head_radii_m=(0.100, 0.078, 0.115),
    thorax_kind="lateral",
    chest_depth_m=0.229,
    chest_width_m=0.330,
    channels=(
        ThoraxChannel("rib4", 0.45, 0.50),
        ThoraxChannel("rib3", 0.40, 0.50),
        ThoraxChannel("rib2", 0.35, 0.50),
        ThoraxChannel("rib1", 0.30, 0.50),
    ),
    rib_stiffness_n_per_m=5.5e3,
    rib_damping_ns_per_m=100.0,
    rib_max_deflection_m=0.110,
    rib_flesh_modulus_pa=8.0e5,
    neck_flexion_nm_per_rad=40.0,
    lumbar_nm_per_rad=300.0,
    iso_code="H3",
)

TABLES: dict[str, DummyTable] = {t.name: t for t in (HIII_3YO, HIII_6YO, SID2S, HUMAN_50M)}
