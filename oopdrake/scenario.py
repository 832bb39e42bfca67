"""Scenario files: the typed YAML schema of one run, and loading it with overrides.

A scenario is a YAML mapping read into :class:`Scenario` with
``pydrake.common.yaml.yaml_load_typed``. Every field has a comment above it saying what it is
and its unit; a numeric field's allowed range (:func:`ranged`) or a string field's choices
(:func:`chosen`) are written once, on the field, and :func:`validate` (the check and its
message) and :func:`schema_markdown` (``oopdrake schema``, ``docs/scenario.md``) read them from
there. ``--set dotted.key=value`` overrides any field before loading.
"""


import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig

from oopdrake.bag.layout import (
    DEFAULT_FACE_TENSION_RADIUS_M,
    DEFAULT_FOOTPRINT_HEIGHT_M,
    DEFAULT_FOOTPRINT_WIDTH_M,
    BagLayout,
)
from oopdrake.bag.lobe_section import SECTION_POINTS
from oopdrake.bag.membrane import PanelContact
from oopdrake.bag.spill import EDGE_SAMPLE_SPACING_M, HOLD_GATE_M
from oopdrake.errors import UserError
from oopdrake.yamltext import as_number
from oopdrake.yamltext import load as load_yaml


@dataclass(frozen=True)
class Range:
    """The allowed values of a numeric field: [low, high], or (low, high] when low is open."""

    low: float
    high: float
    low_open: bool = False

    def contains(self, value: typing.Any) -> bool:
        """Whether ``value`` is a finite number inside the range."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        above = value > self.low if self.low_open else value >= self.low
        return math.isfinite(value) and above and value <= self.high

    def __str__(self) -> str:
        high = "∞)" if math.isinf(self.high) else f"{self.high:g}]"
        return f"{'(' if self.low_open else '['}{self.low:g}, {high}"


def ranged(default: float, low: float, high: float, low_open: bool = False) -> typing.Any:
    """A dataclass field whose allowed range is checked by :func:`validate` and listed by
    :func:`schema_markdown` (the one place the range is written)."""
    return field(default=default, metadata={"range": Range(low, high, low_open)})


def chosen(default: str, *choices: str) -> typing.Any:
    """A string field that must be one of ``choices`` (``default`` first)."""
    return field(default=default, metadata={"choices": (default, *[c for c in choices
                                                                     if c != default])})


@dataclass
class Pose:
    """A rigid pose: translation (m) and roll-pitch-yaw (degrees, extrinsic X-Y-Z)."""

    # Translation x, y, z in m.
    xyz_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Roll, pitch, yaw in degrees.
    rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


def pose_to_transform(pose: Pose) -> RigidTransform:
    """A scenario Pose as a RigidTransform."""
    return RigidTransform(RollPitchYaw(np.radians(pose.rpy_deg)), np.asarray(pose.xyz_m, float))


@dataclass
class VentConfig:
    """A discrete vent hole with the isentropic orifice law."""

    # Vent area in m².
    area_m2: float = ranged(0.0, 0.0, math.inf)
    # Discharge coefficient.
    discharge_coefficient: float = ranged(0.65, 0.0, 1.0, low_open=True)


@dataclass
class AirbagConfig:
    """The bag: inflator, fabric, straps, panel membrane and where the module sits."""

    # Factor A: scale on the reference inflator mass-flow curve (study range 1.4–9.0).
    # 5.2 is the study's nominal inflator.
    mass_flow_scale: float = ranged(5.2, 0.0, 50.0, low_open=True)
    # Factor B: strap length = maximum inflated depth, m (study range 0.14–0.50).
    strap_length_m: float = ranged(0.18, 0.02, 1.0)
    # Factor C: fabric permeability = free-area ratio η of the fabric (study range 0–0.01).
    fabric_permeability: float = ranged(0.005, 0.0, 1.0)
    # Time the inflator fires, s; before it, the folded bag just sits.
    fire_time_s: float = ranged(0.0, 0.0, 2.0)
    # Panel grid on the module face: rows along module y, columns along module x.
    # 10 × 13 gives square 1.2 cm panels on the study's footprint; the study's twelve straps
    # are shared over them. Coarser grids overstate neck loads (docs/convergence.md).
    panel_rows: int = ranged(BagLayout.rows, 1, 50)
    panel_cols: int = ranged(BagLayout.cols, 1, 50)
    # Footprint of the bag on the module face, m (module x and y).
    footprint_width_m: float = ranged(DEFAULT_FOOTPRINT_WIDTH_M, 0.01, 2.0)
    footprint_height_m: float = ranged(DEFAULT_FOOTPRINT_HEIGHT_M, 0.01, 2.0)
    # Depth of the folded bag before firing, m (sets the initial air volume; below the
    # strap length).
    initial_depth_m: float = ranged(BagLayout.initial_depth_m, 0.002, 0.1)
    # Frame the bag module is welded to: "world" or "model_instance::frame".
    mount_frame: str = "world"
    # Pose of the module frame M in the mount frame; M's +z is the deployment axis.
    module_pose: Pose = field(default_factory=Pose)
    # Extra vents (isentropic orifice law); the study's bag has none.
    vents: list[VentConfig] = field(default_factory=list)
    # Convective heat loss to the fabric, W/(m²·K); 0 = adiabatic (study).
    heat_transfer_coefficient_w_per_m2k: float = ranged(0.0, 0.0, 1e4)
    # Panel contact geometry: "rigid" (the default: a one-sided rigid-hydroelastic plate at
    # the face, pushing along the axis plus friction; the occupant's flesh and the gas give the
    # compliance) or "compliant" (a hydroelastic box behind the face with the modulus below).
    panel_contact: str = chosen("rigid" if PanelContact.rigid else "compliant",
                                "rigid", "compliant")
    # Hydroelastic modulus of compliant panel contact boxes, Pa.
    panel_hydroelastic_modulus_pa: float = ranged(PanelContact.hydroelastic_modulus_pa,
                                                  1e3, 1e10)
    # Radius of curvature R of the pressurised face, m: the face between panels carries the
    # Laplace tension T = Δp·R, so a free span of the face curves with radius R on any panel
    # grid. 0 = no tension (panels independent, as pistons).
    face_tension_radius_m: float = ranged(DEFAULT_FACE_TENSION_RADIUS_M, 0.0, 1.0)
    # What a face blocked short of its straps does with its slack side walls: "side_walls"
    # spreads them sideways between the mount and the obstacle (at most (L − q)/2 wide, q the
    # face edge's depth; oopdrake.bag.spill); "none" keeps the plain column of panels.
    spill: str = chosen("side_walls", "side_walls", "none")
    # Spacing of the points along the footprint edge at which the spill tests whether an
    # obstacle holds the edge back, m (its own resolution, independent of the panel grid).
    spill_edge_spacing_m: float = ranged(EDGE_SAMPLE_SPACING_M, 1e-4, 0.05)
    # How close the obstacle in front of an edge point must come to the face edge for the
    # point to be held back, m (a modelling choice: the rigid panels' stand-off from a body
    # they stop on, where fabric would drape; models/README.md).
    spill_hold_gate_m: float = ranged(HOLD_GATE_M, 1e-4, 0.05)
    # Gauss points per smooth piece of a lobe's section (its own resolution: the lobe follows
    # the obstacles above it; oopdrake.bag.lobe_section).
    spill_section_points: int = ranged(SECTION_POINTS, 1, 32)
    # Height of the bag's side walls, the fabric a blocked face spreads into lobes, m; 0 = the
    # strap length (the study's reading: the strap length is the bag's depth, so its walls are
    # as high). A wall higher than the straps is a bag whose tethers are shorter than its
    # side panels (docs/fidelity.md, her upper rib); never below the strap length.
    side_wall_height_m: float = ranged(0.0, 0.0, 2.0)


@dataclass
class OccupantConfig:
    """Where the dummy sits and how its joints are set before it settles under gravity."""

    # Pose of the dummy's base body (pelvis, origin at the H-point; x forward, y left, z up)
    # in the world.
    pose: Pose = field(default_factory=Pose)
    # Initial angles of revolute joints by joint name, degrees (within each joint's limits).
    joint_positions_deg: dict[str, float] = field(default_factory=dict)
    # Side the bag strikes for lateral dummies ("" = the dummy's default): sets the sign of the
    # rib deflection channels (SAE J211: struck-side compression > 0).
    struck_side: str = chosen("", "left", "right", "front")
    # Scale on the dummy's hydroelastic mesh resolution hints (those of its SDF): below 1 a
    # finer flesh mesh, above 1 a coarser one (the mesh column of tools/convergence.py).
    mesh_resolution_scale: float = ranged(1.0, 0.05, 20.0)


def default_plant_config() -> MultibodyPlantConfig:
    """The plant settings of a scenario that sets none: a 5e-5 s discrete step (docs/
    convergence.md), the SAP-family "similar" approximation, hydroelastic contact with point
    fallback for the rigid–rigid pairs."""
    return MultibodyPlantConfig(time_step=5e-5, discrete_contact_approximation="similar",
                                contact_model="hydroelastic_with_fallback")


#: What each field of Drake's MultibodyPlantConfig may be in a scenario (None: any value of its
#: type) and what it does here; the plant reads the rest of its meaning from Drake's docs.
PLANT_FIELDS: dict[str, tuple[Range | tuple[str, ...] | None, str]] = {
    "time_step": (Range(1e-6, 1e-3), "Discrete plant time step, s; the gas, the bag's systems "
                  "and the loggers run at the same period (CFC 1000 needs ≤ 1e-4 s)."),
    "use_sampled_output_ports": (None, "Drake's sampled output ports (the settle branch saves "
                                 "their state)."),
    "penetration_allowance": (Range(0.0, math.inf, low_open=True),
                              "Point-contact penetration allowance, m (rigid–rigid fallback)."),
    "stiction_tolerance": (Range(0.0, math.inf, low_open=True),
                           "Stiction tolerance of the friction model, m/s."),
    "contact_model": (("hydroelastic_with_fallback", "hydroelastic", "point"),
                      "Drake's contact model."),
    "discrete_contact_approximation": (("similar", "sap", "lagged", "tamsi"),
                                       "Drake's discrete contact approximation."),
    "sap_near_rigid_threshold": (Range(0.0, math.inf),
                                 "SAP's near-rigid regime threshold (dimensionless)."),
    "contact_surface_representation": (("polygon", "triangle"),
                                       "Hydroelastic contact surfaces as polygons or triangles."),
    "adjacent_bodies_collision_filters": (None, "Filter contact between bodies joined by a "
                                          "joint."),
}

#: Fields of earlier versions, and where they went.
RENAMED = {"time_step_s": "plant.time_step",
           "discrete_contact_approximation": "plant.discrete_contact_approximation"}


@dataclass
class Scenario:
    """One simulation run: fixture, occupant, airbag, duration and solver settings."""

    # Crash dummy from the registry (oopdrake.occupant.dummies: hiii_3yo, hiii_6yo, sid2s,
    # human_50m), or "" for a bag-only run.
    dummy: str = ""
    # The dummy's placement (ignored without a dummy).
    occupant: OccupantConfig = field(default_factory=OccupantConfig)
    # Simulated duration, s.
    duration_s: float = ranged(0.06, 0.0, 2.0, low_open=True)
    # The MultibodyPlant's settings, as Drake's own MultibodyPlantConfig (plant.time_step, …).
    plant: MultibodyPlantConfig = field(default_factory=default_plant_config)
    # Fixture / interior models as Drake model directives (package://oopdrake/... URIs).
    directives: list[ModelDirective] = field(default_factory=list)
    # The airbag.
    airbag: AirbagConfig = field(default_factory=AirbagConfig)


_OPAQUE = (ModelDirective,)  # validated by Drake, not walked here


def _is_schema(hint: typing.Any) -> bool:
    """Whether a field's type is a mapping of named fields (a dataclass or the plant config)."""
    return hint is MultibodyPlantConfig or (dataclasses.is_dataclass(hint)
                                            and hint not in _OPAQUE)


def _field_types(schema: type) -> dict[str, typing.Any]:
    if schema is MultibodyPlantConfig:
        return {f.name: f.type for f in MultibodyPlantConfig.__fields__}
    return typing.get_type_hints(schema)


def _unknown(where: str, dotted: str, known: str) -> UserError:
    """The error for an unknown field, naming where a renamed one went."""
    moved = RENAMED.get(dotted)
    hint = f"; it is now {moved}" if moved else ""
    return UserError(f"{where}: unknown field '{dotted}'{hint} (known: {known})")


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
    if hint is bool and not isinstance(value, bool):
        raise UserError(f"{where}: {name} = {value!r} must be true or false")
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
            raise _unknown(where, f"{prefix}{key}", ", ".join(sorted(hints)))
        hint = hints[key]
        value = data[key] = _yaml11_number(hint, value)
        _check_scalar(hint, value, where, f"{prefix}{key}")
        if _is_schema(hint):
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
        hints = _field_types(schema) if _is_schema(schema) else {}
        if part not in hints:
            known = ", ".join(sorted(hints)) or "none"
            raise _unknown(f"--set {key}", ".".join(parts[: i + 1]), known)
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


def _constrained_fields(obj: typing.Any, prefix: str = "") -> typing.Iterator[
        tuple[str, typing.Any, Range | tuple[str, ...]]]:
    """(dotted name, value, allowed range or choices) of every constrained field, nested
    included."""
    if isinstance(obj, MultibodyPlantConfig):
        for name, (allowed, _) in PLANT_FIELDS.items():
            if allowed is not None:
                yield f"{prefix}{name}", getattr(obj, name), allowed
        return
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if "range" in f.metadata or "choices" in f.metadata:
            yield name, value, f.metadata.get("range") or f.metadata["choices"]
        elif isinstance(value, MultibodyPlantConfig) or (
                dataclasses.is_dataclass(value) and not isinstance(value, _OPAQUE)):
            yield from _constrained_fields(value, f"{name}.")
        elif isinstance(value, list):
            for i, entry in enumerate(value):
                if dataclasses.is_dataclass(entry) and not isinstance(entry, _OPAQUE):
                    yield from _constrained_fields(entry, f"{name}[{i}].")


def validate(scenario: Scenario, where: str) -> None:
    """Check every numeric range and choice; raise UserError naming the field."""
    for name, value, allowed in _constrained_fields(scenario):
        if isinstance(allowed, Range) and not allowed.contains(value):
            raise UserError(f"{where}: {name} = {value} is outside {allowed}")
        if isinstance(allowed, tuple) and value not in allowed:
            shown = ", ".join(repr(c) if c == "" else c for c in allowed)
            raise UserError(f"{where}: {name} = {value!r}; allowed: {shown}")
    if scenario.airbag.initial_depth_m >= scenario.airbag.strap_length_m:
        raise UserError(f"{where}: airbag.initial_depth_m must be < airbag.strap_length_m")
    wall = scenario.airbag.side_wall_height_m
    if 0.0 < wall < scenario.airbag.strap_length_m:
        raise UserError(f"{where}: airbag.side_wall_height_m = {wall} must be 0 (the strap "
                        f"length) or at least airbag.strap_length_m = "
                        f"{scenario.airbag.strap_length_m}")
    for label, pose in (("airbag.module_pose", scenario.airbag.module_pose),
                        ("occupant.pose", scenario.occupant.pose)):
        if len(pose.xyz_m) != 3 or len(pose.rpy_deg) != 3:
            raise UserError(f"{where}: {label}.xyz_m and .rpy_deg need 3 numbers each")
    if scenario.dummy:
        from oopdrake.occupant import dummies

        try:
            dummies.get(scenario.dummy)
        except (UserError, ValueError, KeyError) as e:
            raise UserError(f"{where}: dummy: {e}") from e


def _field_comments(schema: type) -> dict[str, str]:
    """The comment above each field of a schema class (hardware_sim style), by field name."""
    import inspect

    comments: dict[str, str] = {}
    pending: list[str] = []
    for line in inspect.getsource(schema).splitlines():
        text = line.strip()
        if text.startswith("#"):
            pending.append(text.lstrip("#").strip())
            continue
        name = text.split(":", 1)[0]
        if name.isidentifier() and ":" in text and name in {f.name for f in
                                                             dataclasses.fields(schema)}:
            comments[name] = " ".join(pending) or "(as above)"
        pending = []
    return comments


def schema_rows(schema: type = Scenario, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """(dotted field, default, allowed values, description) of every scenario field."""
    rows = []
    comments = _field_comments(schema)
    hints = _field_types(schema)
    for f in dataclasses.fields(schema):
        name, hint = f"{prefix}{f.name}", hints[f.name]
        if hint is MultibodyPlantConfig:
            rows.append((name, "", "", comments.get(f.name, "")))
            defaults = default_plant_config()
            for key, (allowed, text) in PLANT_FIELDS.items():
                value = getattr(defaults, key)
                shown = repr(value) if isinstance(value, str) else (
                    f"{value:g}" if isinstance(value, float) else str(value).lower())
                allowed_text = (", ".join(repr(c) for c in allowed) if isinstance(allowed, tuple)
                                else str(allowed or ""))
                rows.append((f"{name}.{key}", shown, allowed_text, text))
            continue
        item = typing.get_args(hint)[0] if typing.get_origin(hint) is list else None
        nested = hint if dataclasses.is_dataclass(hint) else item
        if nested is not None and dataclasses.is_dataclass(nested) and nested not in _OPAQUE:
            rows.append((name, "", "", comments.get(f.name, "")))
            rows += schema_rows(nested, f"{name}{'[i]' if item is not None else ''}.")
            continue
        if f.default is not dataclasses.MISSING:
            default = repr(f.default) if isinstance(f.default, str) else f"{f.default:g}" \
                if isinstance(f.default, float) else str(f.default)
        else:
            default = str(f.default_factory())  # type: ignore[misc]
        allowed = f.metadata.get("range") or f.metadata.get("choices") or ""
        if isinstance(allowed, tuple):
            allowed = ", ".join(repr(c) for c in allowed)
        rows.append((name, default, str(allowed), comments.get(f.name, "")))
    return rows


def schema_markdown() -> str:
    """The scenario schema as a Markdown table (``docs/scenario.md``)."""
    lines = ["# Scenario files", "",
             "Every field of a scenario YAML file, its default and the values it may take "
             "(written by `oopdrake schema`, from the field definitions in "
             "`oopdrake/scenario.py`; the checks and error messages come from the same "
             "definitions). Override any field with `--set dotted.field=value`.", "",
             "| field | default | allowed | what it is |", "|---|---|---|---|"]
    for row in schema_rows():
        name, default, allowed, text = (cell.replace("|", "\\|") for cell in row)
        lines.append(f"| `{name}` | {default} | {allowed} | {text} |")
    return "\n".join(lines) + "\n"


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
    out["plant"] = {f.name: getattr(scenario.plant, f.name)
                    for f in MultibodyPlantConfig.__fields__}
    return out
