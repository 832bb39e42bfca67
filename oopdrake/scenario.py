"""Scenario files: the typed YAML schema of one run, and loading it with overrides.

A scenario is a YAML mapping read into :class:`Scenario` with
``pydrake.common.yaml.yaml_load_typed``. Every field has a comment above it saying what it is,
its unit and its allowed range. ``--set dotted.key=value`` overrides any field before loading.
"""


import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.parsing import ModelDirective

from oopdrake.bag.layout import (
    DEFAULT_FACE_TENSION_RADIUS_M,
    DEFAULT_FOOTPRINT_HEIGHT_M,
    DEFAULT_FOOTPRINT_WIDTH_M,
    BagLayout,
)
from oopdrake.bag.membrane import PanelContact
from oopdrake.errors import UserError
from oopdrake.yamltext import as_number
from oopdrake.yamltext import load as load_yaml


@dataclass
class Pose:
    """A rigid pose: translation (m) and roll-pitch-yaw (degrees, extrinsic X-Y-Z)."""

    # Translation x, y, z in m.
    xyz_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Roll, pitch, yaw in degrees.
    rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class VentConfig:
    """A discrete vent hole with the isentropic orifice law."""

    # Vent area in m² (≥ 0).
    area_m2: float = 0.0
    # Discharge coefficient, (0, 1].
    discharge_coefficient: float = 0.65


@dataclass
class AirbagConfig:
    """The bag: inflator, fabric, straps, panel membrane and where the module sits."""

    # Factor A: scale on the reference inflator mass-flow curve (study range 1.4–9.0;
    # allowed (0, 50]). 5.2 is the study's nominal inflator.
    mass_flow_scale: float = 5.2
    # Factor B: strap length = maximum inflated depth, m (study range 0.14–0.50;
    # allowed [0.02, 1.0]).
    strap_length_m: float = 0.18
    # Factor C: fabric permeability = free-area ratio η of the fabric (study range 0–0.01;
    # allowed [0, 1]).
    fabric_permeability: float = 0.005
    # Time the inflator fires, s (≥ 0); before it, the folded bag just sits.
    fire_time_s: float = 0.0
    # Panel grid on the module face: rows along module y, columns along module x (≥ 1 each).
    # 10 × 13 gives square 1.2 cm panels on the study's footprint; the study's twelve straps
    # are shared over them. Coarser grids overstate neck loads (docs/convergence.md).
    panel_rows: int = BagLayout.rows
    panel_cols: int = BagLayout.cols
    # Footprint of the bag on the module face, m (module x and y).
    footprint_width_m: float = DEFAULT_FOOTPRINT_WIDTH_M
    footprint_height_m: float = DEFAULT_FOOTPRINT_HEIGHT_M
    # Depth of the folded bag before firing, m (sets the initial air volume).
    initial_depth_m: float = 0.005
    # Frame the bag module is welded to: "world" or "model_instance::frame".
    mount_frame: str = "world"
    # Pose of the module frame M in the mount frame; M's +z is the deployment axis.
    module_pose: Pose = field(default_factory=Pose)
    # Extra vents (isentropic orifice law); the study's bag has none.
    vents: list[VentConfig] = field(default_factory=list)
    # Convective heat loss to the fabric, W/(m²·K) (≥ 0); 0 = adiabatic (study).
    heat_transfer_coefficient_w_per_m2k: float = 0.0
    # Panel contact geometry: "rigid" (the default: a one-sided rigid-hydroelastic plate at
    # the face, pushing along the axis plus friction; the occupant's flesh and the gas give the
    # compliance) or "compliant" (a hydroelastic box behind the face with the modulus below).
    panel_contact: str = "rigid" if PanelContact.rigid else "compliant"
    # Hydroelastic modulus of compliant panel contact boxes, Pa, [1e3, 1e10].
    panel_hydroelastic_modulus_pa: float = PanelContact.hydroelastic_modulus_pa
    # Radius of curvature R of the pressurised face, m, [0, 1]: the face between panels
    # carries the Laplace tension T = Δp·R, so a free span of the face curves with radius R on
    # any panel grid. 0 = no tension (panels independent, as pistons).
    face_tension_radius_m: float = DEFAULT_FACE_TENSION_RADIUS_M


@dataclass
class OccupantConfig:
    """Where the dummy sits and how its joints are set before it settles under gravity."""

    # Pose of the dummy's base body (pelvis, origin at the H-point; x forward, y left, z up)
    # in the world.
    pose: Pose = field(default_factory=Pose)
    # Initial angles of revolute joints by joint name, degrees (within each joint's limits).
    joint_positions_deg: dict[str, float] = field(default_factory=dict)
    # Side the bag strikes for lateral dummies ("left" or "right"; "" = the dummy's default):
    # sets the sign of the rib deflection channels (SAE J211: struck-side compression > 0).
    struck_side: str = ""


@dataclass
class Scenario:
    """One simulation run: fixture, occupant, airbag, duration and solver settings."""

    # Crash dummy from the registry (oopdrake.dummies: hiii_3yo, hiii_6yo, sid2s, human_50m),
    # or "" for a bag-only run.
    dummy: str = ""
    # The dummy's placement (ignored without a dummy).
    occupant: OccupantConfig = field(default_factory=OccupantConfig)
    # Simulated duration, s, (0, 2].
    duration_s: float = 0.06
    # Discrete plant time step, s, [1e-6, 1e-3]; the gas is updated at the same period.
    time_step_s: float = 5e-5
    # MultibodyPlant discrete contact approximation: "similar", "sap", "lagged" or "tamsi".
    discrete_contact_approximation: str = "similar"
    # Fixture / interior models as Drake model directives (package://oopdrake/... URIs).
    directives: list[ModelDirective] = field(default_factory=list)
    # The airbag.
    airbag: AirbagConfig = field(default_factory=AirbagConfig)


#: Allowed closed ranges of numeric fields (dotted name → (low, high, low_open)).
_RANGES: dict[str, tuple[float, float, bool]] = {
    "duration_s": (0.0, 2.0, True),
    "time_step_s": (1e-6, 1e-3, False),
    "airbag.mass_flow_scale": (0.0, 50.0, True),
    "airbag.strap_length_m": (0.02, 1.0, False),
    "airbag.fabric_permeability": (0.0, 1.0, False),
    "airbag.fire_time_s": (0.0, 2.0, False),
    "airbag.panel_rows": (1, 50, False),
    "airbag.panel_cols": (1, 50, False),
    "airbag.footprint_width_m": (0.01, 2.0, False),
    "airbag.footprint_height_m": (0.01, 2.0, False),
    "airbag.initial_depth_m": (0.002, 0.1, False),
    "airbag.heat_transfer_coefficient_w_per_m2k": (0.0, 1e4, False),
    "airbag.panel_hydroelastic_modulus_pa": (1e3, 1e10, False),
    "airbag.face_tension_radius_m": (0.0, 1.0, False),
}
_APPROXIMATIONS = ("similar", "sap", "lagged", "tamsi")
_OPAQUE = (ModelDirective,)  # validated by Drake, not walked here


def _field_types(schema: type) -> dict[str, typing.Any]:
    return typing.get_type_hints(schema)


def _yaml11_number(hint: typing.Any, value: typing.Any) -> typing.Any:
    """YAML 1.1 reads ``1e-4`` (no dot) as a string: read it as the number it is."""
    if hint is float:
        return as_number(value)
    if hint == list[float] and isinstance(value, list):
        return [as_number(v) for v in value]
    return value


def _check_scalar(hint: typing.Any, value: typing.Any, where: str, name: str) -> None:
    """Reject a value of the wrong type for a number, string or list-of-numbers field."""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if hint is float and not number:
        raise UserError(f"{where}: {name} = {value!r} must be a number")
    if hint is int and not (number and float(value).is_integer()):
        raise UserError(f"{where}: {name} = {value!r} must be an integer")
    if hint is str and not isinstance(value, str):
        raise UserError(f"{where}: {name} = {value!r} must be a string")
    if hint == list[float] and not (isinstance(value, list) and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
        raise UserError(f"{where}: {name} = {value!r} must be a list of numbers")


def _check_keys(schema: type, data: typing.Any, where: str, prefix: str = "") -> None:
    """Reject unknown keys with their dotted name (Drake's message lacks the path)."""
    if not isinstance(data, dict):
        raise UserError(f"{where}: {prefix.rstrip('.') or 'the file'} must be a mapping, "
                        f"got {type(data).__name__}")
    hints = _field_types(schema)
    for key, value in data.items():
        if key not in hints:
            known = ", ".join(sorted(hints))
            raise UserError(f"{where}: unknown field '{prefix}{key}' (known: {known})")
        hint = hints[key]
        value = data[key] = _yaml11_number(hint, value)
        _check_scalar(hint, value, where, f"{prefix}{key}")
        if dataclasses.is_dataclass(hint) and hint not in _OPAQUE:
            _check_keys(hint, value, where, f"{prefix}{key}.")
        origin = typing.get_origin(hint)
        if origin is list and value is not None:
            (item,) = typing.get_args(hint)
            if not isinstance(value, list):
                raise UserError(f"{where}: field '{prefix}{key}' must be a list")
            if dataclasses.is_dataclass(item) and item not in _OPAQUE:
                for i, entry in enumerate(value):
                    _check_keys(item, entry, where, f"{prefix}{key}[{i}].")


def _apply_override(data: dict, assignment: str, where: str) -> None:
    """Apply one ``dotted.key=value`` (value parsed as YAML) to the raw mapping."""
    if "=" not in assignment:
        raise UserError(f"--set {assignment!r}: expected dotted.key=value")
    key, text = assignment.split("=", 1)
    parts = key.strip().split(".")
    schema: typing.Any = Scenario
    node = data
    for i, part in enumerate(parts):
        hints = _field_types(schema) if dataclasses.is_dataclass(schema) else {}
        if part not in hints:
            known = ", ".join(sorted(hints)) or "none"
            raise UserError(f"--set {key}: unknown field '{'.'.join(parts[: i + 1])}' "
                            f"(known here: {known})")
        if i == len(parts) - 1:
            try:
                node[part] = yaml.safe_load(text)
            except yaml.YAMLError as e:
                raise UserError(f"--set {key}: value {text!r} is not valid YAML") from e
        else:
            schema = hints[part]
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise UserError(f"{where}: field '{'.'.join(parts[: i + 1])}' is not a mapping")
            node = child


def check_field(dotted: str) -> None:
    """Raise UserError unless ``dotted`` names a settable Scenario field (for DoE factors)."""
    try:
        _apply_override({}, f"{dotted}=0", "<design>")
    except UserError as e:
        raise UserError(str(e).split(": ", 1)[-1]) from None


def _get(obj: typing.Any, dotted: str) -> typing.Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def validate(scenario: Scenario, where: str) -> None:
    """Check every numeric range and choice; raise UserError naming the field."""
    for name, (low, high, low_open) in _RANGES.items():
        value = _get(scenario, name)
        ok = isinstance(value, int | float) and math.isfinite(value)
        ok = ok and (value > low if low_open else value >= low) and value <= high
        if not ok:
            bracket = "(" if low_open else "["
            raise UserError(f"{where}: {name} = {value} is outside {bracket}{low}, {high}]")
    if scenario.discrete_contact_approximation not in _APPROXIMATIONS:
        raise UserError(f"{where}: discrete_contact_approximation = "
                        f"{scenario.discrete_contact_approximation!r}; allowed: "
                        f"{', '.join(_APPROXIMATIONS)}")
    if scenario.airbag.panel_contact not in ("compliant", "rigid"):
        raise UserError(f"{where}: airbag.panel_contact = {scenario.airbag.panel_contact!r}; "
                        "allowed: compliant, rigid")
    if scenario.airbag.initial_depth_m >= scenario.airbag.strap_length_m:
        raise UserError(f"{where}: airbag.initial_depth_m must be < airbag.strap_length_m")
    for label, pose in (("airbag.module_pose", scenario.airbag.module_pose),
                        ("occupant.pose", scenario.occupant.pose)):
        if len(pose.xyz_m) != 3 or len(pose.rpy_deg) != 3:
            raise UserError(f"{where}: {label}.xyz_m and .rpy_deg need 3 numbers each")
    for i, vent in enumerate(scenario.airbag.vents):
        if not (vent.area_m2 >= 0.0 and 0.0 < vent.discharge_coefficient <= 1.0):
            raise UserError(f"{where}: airbag.vents[{i}] needs area_m2 ≥ 0 and "
                            f"discharge_coefficient in (0, 1]")
    if scenario.occupant.struck_side not in ("", "left", "right", "front"):
        raise UserError(f"{where}: occupant.struck_side = {scenario.occupant.struck_side!r}; "
                        "allowed: left, right, front or empty")
    if scenario.dummy:
        from oopdrake import dummies

        try:
            dummies.get(scenario.dummy)
        except (UserError, ValueError, KeyError) as e:
            raise UserError(f"{where}: dummy: {e}") from e


def load_scenario(path: str | Path | None = None, overrides: typing.Sequence[str] = (),
                  data: str | None = None) -> Scenario:
    """Read a scenario file (or YAML text), apply ``--set`` overrides, type-check, validate."""
    where = str(path) if path is not None else "<scenario>"
    if data is None:
        if path is None:
            raise UserError("load_scenario needs a path or data")
        p = Path(path)
        if not p.is_file():
            raise UserError(f"{where}: no such scenario file")
        try:
            data = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise UserError(f"{where}: cannot read ({e.__class__.__name__})") from e
    raw = load_yaml(data, where)
    if raw is None:
        raise UserError(f"{where}: the file is empty; a scenario is a YAML mapping")
    if not isinstance(raw, dict):
        raise UserError(f"{where}: the top level must be a mapping of fields, "
                        f"got a {type(raw).__name__}")
    for assignment in overrides:
        _apply_override(raw, assignment, where)
    _check_keys(Scenario, raw, where)
    try:
        scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(raw))
    except (RuntimeError, ValueError, TypeError) as e:
        message = str(e).splitlines()[0] if str(e) else e.__class__.__name__
        raise UserError(f"{where}: {message}") from e
    validate(scenario, where)
    return scenario


def scenario_parameters(scenario: Scenario) -> dict[str, typing.Any]:
    """The scenario as a plain dict (for summary.json); directives kept as YAML text."""
    out = dataclasses.asdict(dataclasses.replace(scenario, directives=[]))
    out["directives"] = [str(d) for d in scenario.directives]
    return out
