"""Registry of the dummy models: SDF path, sensor frames and joints, injury constants.

>>> spec = get("sid2s")
>>> spec.deflection_joints["rib_upper"]
'rib_upper_joint'

``add_dummy(plant, parser, name)`` parses the SDF into a plant (before ``Finalize``) and adds
the force elements the SDF cannot express (prismatic rib/sternum springs). Injury constants
(VC, Nij intercepts, condyle offset) and IARVs are read lazily from
``oopdrake.injury.constants.DUMMY_CONSTANTS`` and ``oopdrake.injury.iarv.IARVS``; while those
modules are absent the corresponding fields are ``None``.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from oopdrake.errors import UserError
from oopdrake.occupant.dummies.layout import make_layout
from oopdrake.occupant.dummies.tables import TABLES, DummyTable

if TYPE_CHECKING:  # pragma: no cover
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import ModelInstanceIndex

MODELS_DIR = Path(__file__).resolve().parents[3] / "models"
PACKAGE_XML = MODELS_DIR / "package.xml"
NAMES: tuple[str, ...] = tuple(TABLES)

__all__ = ["DummySpec", "NAMES", "PACKAGE_XML", "add_dummy", "get"]


@dataclass(frozen=True)
class DummySpec:
    """Everything a scenario or sensor needs to know about one dummy model.

    Sign conventions (SAE J211): a deflection channel reads ``deflection_sign[ch] * q`` where q
    is the prismatic joint position; that is positive for a blow to the struck side (lateral
    dummies) or to the front (sternum). Lateral rib joints move along the model's -y axis (a
    blow on the left pushes the rib band to the right: q > 0), so ``struck_side="left"`` gives
    sign +1 and ``"right"`` gives -1; use :meth:`with_struck_side` to change it.
    """

    name: str
    title: str
    sdf_path: Path
    package_uri: str
    iso_code: str  #: ISO/TS 13499 (ISO-MME) dummy code, "fine location 3"
    base_body: str  #: floating base body; its frame is the model frame (H-point)
    head_body: str
    head_cg_offset_m: tuple[float, float, float]  #: head CG in the head body frame
    upper_neck_joint: str  #: child = head; joint frame = upper neck load cell
    lower_neck_joint: str  #: parent = thoracic spine; joint frame = lower neck load cell
    deflection_joints: Mapping[str, str]  #: channel -> prismatic joint
    deflection_sign: Mapping[str, float]  #: channel -> +1 / -1 (see class docstring)
    deflection_axis: str  #: "lateral" or "anterior-posterior"
    struck_side: str  #: "left" / "right" (lateral) or "front" (sternum)
    rib_stiffness_n_per_m: Mapping[str, float]  #: channel -> spring rate, N/m
    rib_damping_ns_per_m: float
    total_mass_kg: float  #: published total mass the model reproduces
    segment_masses_kg: Mapping[str, tuple[tuple[str, ...], float]]  #: segment -> (bodies, kg)
    sitting_height_m: float
    #: joint -> (range of motion, stop stiffness, stop damping, damping ramp) of the joints with
    #: an elastic end stop (the neck in rad, N m/rad, N m s/rad, rad; the deflection channels
    #: in m, N/m, N s/m, m; see oopdrake.occupant.joint_stops).
    end_stops: Mapping[str, tuple[float, float, float, float]] = field(
        default_factory=lambda: MappingProxyType({}))
    # Injury constants from oopdrake.injury (None while that module is absent).
    vc_scale_factor: float | None = None
    deformation_constant_m: float | None = None
    fzc_tension_n: float | None = None
    fzc_compression_n: float | None = None
    myc_flexion_nm: float | None = None
    myc_extension_nm: float | None = None
    condyle_offset_m: float | None = None
    iarvs: Mapping[str, float] | None = None
    #: Maxwell arm of the rib damping material per channel (in the SDF: a node link on the
    #: rib's axis behind a dashpot, ``<channel>_damping_joint``, and a bushing to the rib):
    #: stiffness N/m (0 = none) and relaxation time s.
    rib_viscoelastic_stiffness_n_per_m: float = 0.0
    rib_viscoelastic_relaxation_s: float = 0.0

    @property
    def damping_joints(self) -> tuple[str, ...]:
        """The node joints of the rib damping material's Maxwell arms (none without them)."""
        if self.rib_viscoelastic_stiffness_n_per_m <= 0.0:
            return ()
        return tuple(j.removesuffix("_joint") + "_damping_joint"
                     for j in self.deflection_joints.values())

    @property
    def channels(self) -> tuple[str, ...]:
        """Deflection channel names in model order (upper to lower)."""
        return tuple(self.deflection_joints)

    def with_struck_side(self, side: str) -> DummySpec:
        """A copy with the deflection signs for ``side`` ("left"/"right"; lateral dummies)."""
        if self.deflection_axis != "lateral":
            if side != self.struck_side:
                raise UserError(f"dummy {self.name}: struck side is fixed to {self.struck_side!r}")
            return self
        if side not in ("left", "right"):
            raise UserError(f"dummy {self.name}: struck_side = {side!r} is not 'left' or 'right'")
        sign = 1.0 if side == "left" else -1.0
        return dataclasses.replace(
            self,
            struck_side=side,
            deflection_sign=MappingProxyType({c: sign for c in self.deflection_joints}),
        )


def _injury_constants(name: str) -> dict[str, Any]:
    """Lazily read VC/Nij constants and IARVs from oopdrake.injury (empty if absent)."""
    out: dict[str, Any] = {}
    try:
        from oopdrake.injury.constants import DUMMY_CONSTANTS
    except ImportError:
        DUMMY_CONSTANTS = None  # noqa: N806
    if DUMMY_CONSTANTS is not None and name in DUMMY_CONSTANTS:
        c = DUMMY_CONSTANTS[name]
        for f in ("vc_scale_factor", "deformation_constant_m", "fzc_tension_n",
                  "fzc_compression_n", "myc_flexion_nm", "myc_extension_nm", "condyle_offset_m"):
            out[f] = getattr(c, f, None)
    try:
        from oopdrake.injury.iarv import IARVS
    except ImportError:
        IARVS = None  # noqa: N806
    if IARVS is not None and name in IARVS:
        out["iarvs"] = MappingProxyType(dict(IARVS[name]))
    return out


@cache
def _spec(name: str) -> DummySpec:
    t: DummyTable = TABLES[name]
    lay = make_layout(t)
    channels = tuple(c.channel for c in t.channels)
    lateral = t.thorax_kind == "lateral"
    side = t.default_struck_side
    sign = 1.0 if (not lateral or side == "left") else -1.0
    return DummySpec(
        name=name,
        title=t.title,
        sdf_path=MODELS_DIR / "sdf" / f"{name}.sdf",
        package_uri=f"package://oopdrake/sdf/{name}.sdf",
        iso_code=t.iso_code,
        base_body="pelvis",
        head_body="head",
        head_cg_offset_m=(0.0, 0.0, 0.0),
        upper_neck_joint="upper_neck_joint",
        lower_neck_joint="lower_neck_joint",
        deflection_joints=MappingProxyType({c: f"{c}_joint" for c in channels}),
        deflection_sign=MappingProxyType({c: sign for c in channels}),
        deflection_axis="lateral" if lateral else "anterior-posterior",
        struck_side=side,
        rib_stiffness_n_per_m=MappingProxyType({c.channel: c.stiffness(t) for c in t.channels}),
        rib_damping_ns_per_m=t.rib_damping_ns_per_m,
        total_mass_kg=t.total_mass_kg,
        segment_masses_kg=MappingProxyType(dict(lay.segments)),
        sitting_height_m=t.sitting_height_m,
        rib_viscoelastic_stiffness_n_per_m=t.rib_viscoelastic_stiffness_n_per_m,
        rib_viscoelastic_relaxation_s=t.rib_viscoelastic_relaxation_s,
        end_stops=MappingProxyType({
            j.name: (j.stop_range_rad, j.stop_stiffness_nm_per_rad, j.stop_damping_nms_per_rad,
                     j.stop_damping_ramp)
            for j in lay.joints if j.stop_range_rad > 0.0}),
        **_injury_constants(name),
    )


def get(name: str) -> DummySpec:
    """The spec of dummy ``name`` (one of :data:`NAMES`); unknown names raise UserError."""
    if name not in TABLES:
        raise UserError(f"dummy = {name!r} is not a known dummy; known: {', '.join(NAMES)}")
    spec = _spec(name)
    if spec.vc_scale_factor is None or spec.iarvs is None:
        # The injury modules may have appeared since the spec was cached.
        extra = _injury_constants(name)
        if extra:
            _spec.cache_clear()
            spec = dataclasses.replace(_spec(name), **extra)
    return spec


#: Limb joints whose spring holds the posture the dummy is set in. A dummy's limb joints are
#: friction joints that a technician sets (to hold about 1 g) and that stay where they were put;
#: the model's limb spring stands for that hold, so its reference is the posed angle. The
#: spine and neck are elastomer columns with a built-in neutral posture: their springs keep
#: the design (zero) reference.
POSTURE_HELD_JOINT_PREFIXES = ("shoulder_", "elbow_", "hip_", "knee_")


def posture_held(joint_name: str) -> bool:
    """True for a limb joint whose spring reference follows the posed angle."""
    return joint_name.startswith(POSTURE_HELD_JOINT_PREFIXES)


def _with_spring_references(sdf: str, references_rad: Mapping[str, float]) -> str:
    """The SDF text with each named revolute joint's ``spring_reference`` set (rad); names the
    SDF does not have are left for the caller's joint lookup to report."""
    for joint, angle in references_rad.items():
        pattern = re.compile(
            rf'(<joint name="{re.escape(joint)}" type="revolute">'
            r"(?:(?!</joint>).)*?<spring_reference>)[^<]*(</spring_reference>)", re.S)
        sdf = pattern.sub(rf"\g<1>{float(angle)!r}\g<2>", sdf, count=1)
    return sdf


def add_dummy(
    plant: MultibodyPlant,
    parser: Parser,
    name: str,
    model_instance_name: str | None = None,
    posture_rad: Mapping[str, float] | None = None,
) -> ModelInstanceIndex:
    """Parse dummy ``name`` into ``plant`` (not yet finalized) and add its rib springs.

    ``model_instance_name`` renames the model instance (to place two copies of one dummy).
    ``posture_rad`` (joint name → angle) sets the spring reference of the posed limb joints
    (:func:`posture_held`) to their posed angle, so the limbs stay where the scenario sets them
    instead of springing back to the design posture; it does not set the angles themselves,
    and a name the dummy does not have is the caller's to report (it finds no such joint).
    Returns the model instance index. The model floats; pose its base body ``pelvis``.
    """
    from pydrake.multibody.tree import PrismaticSpring

    spec = get(name)
    if not parser.package_map().Contains("oopdrake"):
        parser.package_map().AddPackageXml(str(PACKAGE_XML))
    references = {j: a for j, a in (posture_rad or {}).items() if posture_held(j)}
    if model_instance_name is not None or references:
        text = spec.sdf_path.read_text()
        if model_instance_name is not None:
            text = text.replace(f'<model name="{name}">',
                                f'<model name="{model_instance_name}">', 1)
        text = _with_spring_references(text, references)
        (instance,) = parser.AddModelsFromString(text, "sdf")
    else:
        (instance,) = parser.AddModels(url=spec.package_uri)
    for channel, joint_name in spec.deflection_joints.items():
        joint = plant.GetJointByName(joint_name, instance)
        plant.AddForceElement(PrismaticSpring(joint, 0.0, spec.rib_stiffness_n_per_m[channel]))
    return instance
