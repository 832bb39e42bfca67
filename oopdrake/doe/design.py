"""Designs of experiments: factors, run tables, design files.

* ``full_factorial``: the two-level 2^k in Yates standard order (screening), centre points
  optional.
* ``face_centered_ccd``: the 2^k cube (same labels, so a finished 2^k batch in the same folder is
  reused by resume), the 2k axial points at ±1 on one factor (``axial_A-`` ...) and centre
  points (default 1: a deterministic simulator gives the same number at every centre). Face
  centred (α = 1), so every point stays inside the factor ranges.
* ``box_behnken``: the edge mid-points (±1, ±1 on two factors, 0 on the rest; ``edge_A-B+``
  ...) and centre points (default 1); needs at least 3 factors.
* ``latin_hypercube`` / ``sobol``: ``points`` space-filling points inside the ranges
  (``scipy.stats.qmc``, scrambled, seeded by ``seed``), labelled ``lhs_1`` / ``sobol_1`` ...

The CCD's axial block and the Box–Behnken points come from ``pydoe``. No Drake here: plain
numpy / pandas / PyYAML. The scenario layer checks that a factor's ``field`` exists by passing
``validate_field`` to :func:`load_design`.

Design file (YAML)::

    design: full_factorial          # or face_centered_ccd, box_behnken, latin_hypercube, sobol
    center_points: 0                # optional, integer >= 0 (default 0; 1 for CCD and BBD)
    points: 16                      # latin_hypercube / sobol only: number of points
    seed: 1                         # optional, integer >= 0; omitted -> run in standard order
    factors:
      A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0, name: mass flow rate scale}
      B: {field: airbag.strap_length_m, low: 0.14, high: 0.50, name: strap length, unit: m}
    configurations: [scenarios/a.yaml, scenarios/b.yaml]   # optional
    goals: [{response: max_iarv_pct, goal: minimize}]      # optional: oopdrake optimize

Relative configuration paths are looked up relative to the current working directory first and
then relative to the folder of the design file; the first existing file wins, otherwise the load
fails. Levels may be written as YAML numbers or as numeric strings (``"1e-2"``: PyYAML reads
``1e-2`` without a dot as a string).
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from oopdrake.doe.goals import Goal, parse_goals
from oopdrake.errors import UserError
from oopdrake.yamltext import finite_number
from oopdrake.yamltext import load as load_yaml

__all__ = [
    "DESIGN_TYPES",
    "Design",
    "Factor",
    "box_behnken",
    "face_centered_ccd",
    "full_factorial",
    "space_filling",
    "load_design",
    "randomized_run_order",
    "yates_labels",
]

DESIGN_TYPES = ("full_factorial", "face_centered_ccd", "box_behnken", "latin_hypercube", "sobol")
#: Designs with a ``points`` count (space-filling) and the label prefix of their points.
SPACE_FILLING = {"latin_hypercube": "lhs", "sobol": "sobol"}
#: Default centre points per design type (one is enough for a deterministic simulator).
DEFAULT_CENTER_POINTS = {"full_factorial": 0, "face_centered_ccd": 1, "box_behnken": 1,
                         "latin_hypercube": 0, "sobol": 0}
_FACTOR_KEY = re.compile(r"^[A-Z]$")
_TOP_KEYS = ("design", "center_points", "points", "seed", "factors", "configurations", "goals")
_FACTOR_KEYS = ("field", "low", "high", "name", "unit")
_MAX_FACTORS = 15


@dataclass(frozen=True)
class Factor:
    """One two-level factor: ``key`` (a capital letter), the scenario ``field`` it sets, levels."""

    key: str
    field: str
    low: float
    high: float
    name: str = ""
    unit: str = ""

    def __post_init__(self) -> None:
        who = f"factor {self.key!r}"
        if not isinstance(self.key, str) or not _FACTOR_KEY.match(self.key):
            raise UserError(f"{who}: the key must be a single capital letter A-Z")
        if not isinstance(self.field, str) or not self.field.strip():
            raise UserError(f"{who}: 'field' must be a non-empty string (a scenario field path)")
        for attr in ("low", "high"):
            value = getattr(self, attr)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise UserError(f"{who}: {attr} = {value!r} is not a number")
            if not math.isfinite(value):
                raise UserError(f"{who}: {attr} = {value!r} must be a finite number")
            object.__setattr__(self, attr, float(value))
        if self.low == self.high:
            raise UserError(
                f"{who} ({self.field}): low == high == {self.low:g}; the two levels must differ"
            )
        for attr in ("name", "unit"):
            if not isinstance(getattr(self, attr), str):
                raise UserError(f"{who}: {attr} must be a string")

    @property
    def center(self) -> float:
        """Mid-point of the two levels (coded 0)."""
        return 0.5 * (self.low + self.high)

    @property
    def half_range(self) -> float:
        """Half the distance between the levels (one coded unit)."""
        return 0.5 * (self.high - self.low)

    def to_coded(self, actual: Any) -> Any:
        """Actual value(s) -> coded value(s) (low -> -1, high -> +1)."""
        return (np.asarray(actual, dtype=float) - self.center) / self.half_range

    def to_actual(self, coded: Any) -> Any:
        """Coded value(s) -> actual value(s)."""
        return self.center + np.asarray(coded, dtype=float) * self.half_range

    @property
    def label(self) -> str:
        """``"A: strap length [m]"``-style label for tables and plots."""
        text = f"{self.key}: {self.name or self.field}"
        return f"{text} [{self.unit}]" if self.unit else text


def yates_labels(keys: Sequence[str]) -> list[str]:
    """Treatment-combination labels in Yates standard order: (1), a, b, ab, c, ..."""
    labels = []
    for i in range(2 ** len(keys)):
        text = "".join(k.lower() for j, k in enumerate(keys) if (i >> j) & 1)
        labels.append(text or "(1)")
    return labels


def _check_factor_list(factors: Sequence[Factor]) -> None:
    if not factors:
        raise UserError("a full factorial needs at least one factor")
    if len(factors) > _MAX_FACTORS:
        raise UserError(f"{len(factors)} factors: at most {_MAX_FACTORS} are supported")
    for f in factors:
        if not isinstance(f, Factor):
            raise UserError(f"factors must be Factor objects, got {type(f).__name__}")
    keys = [f.key for f in factors]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise UserError(f"duplicate factor key(s) {', '.join(dup)}")


def _check_center_points(center_points: Any) -> int:
    if isinstance(center_points, bool) or not isinstance(center_points, int | np.integer):
        raise UserError(f"center_points = {center_points!r} must be an integer >= 0")
    if center_points < 0:
        raise UserError(f"center_points = {center_points} must be an integer >= 0")
    return int(center_points)


def full_factorial(factors: Sequence[Factor], center_points: int = 0) -> pd.DataFrame:
    """2^k run table in Yates standard order, centre points (if any) appended at the end.

    Columns: ``std_order`` (1-based), ``label`` ((1), a, b, ab, ... ; ``center`` for centre
    points), ``point_type`` (``factorial`` / ``center``), ``<key>_coded`` (-1/+1, 0 at the
    centre) and ``<key>`` (actual levels), in factor order.
    """
    _check_factor_list(factors)
    center_points = _check_center_points(center_points)
    k = len(factors)
    n_fact = 2**k
    n = n_fact + int(center_points)
    idx = np.arange(n_fact)
    coded = {
        f.key: np.concatenate([np.where((idx >> j) & 1, 1.0, -1.0), np.zeros(center_points)])
        for j, f in enumerate(factors)
    }
    data: dict[str, Any] = {
        "std_order": np.arange(1, n + 1),
        "label": yates_labels([f.key for f in factors]) + ["center"] * center_points,
        "point_type": ["factorial"] * n_fact + ["center"] * center_points,
    }
    for f in factors:
        data[f"{f.key}_coded"] = coded[f.key]
    for f in factors:
        data[f.key] = f.to_actual(coded[f.key])
    return pd.DataFrame(data)


def _point_table(factors: Sequence[Factor], coded: np.ndarray, labels: Sequence[str],
                 point_types: Sequence[str]) -> pd.DataFrame:
    """A run table (the columns of :func:`full_factorial`) from coded points, one row each."""
    data: dict[str, Any] = {
        "std_order": np.arange(1, len(labels) + 1),
        "label": list(labels),
        "point_type": list(point_types),
    }
    for j, f in enumerate(factors):
        data[f"{f.key}_coded"] = coded[:, j].astype(float)
    for j, f in enumerate(factors):
        data[f.key] = f.to_actual(coded[:, j])
    return pd.DataFrame(data)


def _signed(key: str, coded: float) -> str:
    return f"{key}{'-' if coded < 0 else '+'}"


def face_centered_ccd(factors: Sequence[Factor], center_points: int = 1) -> pd.DataFrame:
    """Face-centred central composite design: the 2^k cube in Yates order (the labels and
    levels of :func:`full_factorial`), the 2k axial points ``axial_A-``, ``axial_A+``, ...
    (±1 on one factor, 0 on the others), then the centre points."""
    from pydoe import ccdesign

    _check_factor_list(factors)
    center_points = _check_center_points(center_points)
    if len(factors) < 2:
        raise UserError("a central composite design needs at least 2 factors (with one, its "
                        "axial points are its cube points); use full_factorial with "
                        "center_points")
    cube = full_factorial(factors, 0)
    keys = [f.key for f in factors]
    points = ccdesign(len(factors), center=(0, 0), face="ccf")
    axial = points[np.count_nonzero(points, axis=1) == 1]
    axial_labels = [f"axial_{_signed(keys[int(np.flatnonzero(p)[0])], p[np.flatnonzero(p)[0]])}"
                    for p in axial]
    coded = np.vstack([cube[[f"{k}_coded" for k in keys]].to_numpy(), axial,
                       np.zeros((center_points, len(keys)))])
    labels = list(cube["label"]) + axial_labels + ["center"] * center_points
    kinds = ["factorial"] * len(cube) + ["axial"] * len(axial) + ["center"] * center_points
    return _point_table(factors, coded, labels, kinds)


def box_behnken(factors: Sequence[Factor], center_points: int = 1) -> pd.DataFrame:
    """Box–Behnken design (k >= 3): every pair of factors at (±1, ±1) with the others at 0
    (``edge_A-B+`` ...), then the centre points."""
    from pydoe import bbdesign

    _check_factor_list(factors)
    center_points = _check_center_points(center_points)
    if len(factors) < 3:
        raise UserError(f"a Box-Behnken design needs at least 3 factors, got {len(factors)}")
    keys = [f.key for f in factors]
    edges = bbdesign(len(factors), center=0)
    labels = ["edge_" + "".join(_signed(keys[j], p[j]) for j in np.flatnonzero(p))
              for p in edges]
    coded = np.vstack([edges, np.zeros((center_points, len(keys)))])
    return _point_table(factors, coded, labels + ["center"] * center_points,
                        ["edge"] * len(edges) + ["center"] * center_points)


def space_filling(factors: Sequence[Factor], kind: str, points: int,
                  seed: int | None = None) -> pd.DataFrame:
    """``points`` space-filling points inside the factor ranges: a Latin hypercube or a
    scrambled Sobol' sequence (``scipy.stats.qmc``, seeded: the same seed gives the same
    points), labelled ``lhs_1`` / ``sobol_1`` ..."""
    from scipy.stats import qmc

    _check_factor_list(factors)
    if kind not in SPACE_FILLING:
        raise UserError(f"design = {kind!r} is not space-filling; allowed: "
                        f"{', '.join(SPACE_FILLING)}")
    k = len(factors)
    if isinstance(points, bool) or not isinstance(points, int | np.integer) or points < k + 1:
        raise UserError(f"points = {points!r} must be an integer >= {k + 1} (one more than the "
                        "number of factors)")
    rng = np.random.default_rng(0 if seed is None else int(seed))
    engine = (qmc.LatinHypercube(d=k, rng=rng) if kind == "latin_hypercube"
              else qmc.Sobol(d=k, scramble=True, rng=rng))
    with warnings.catch_warnings():  # Sobol' balance wants 2^m points; any count is allowed
        warnings.simplefilter("ignore", UserWarning)
        unit = engine.random(int(points))
    prefix = SPACE_FILLING[kind]
    return _point_table(factors, 2.0 * unit - 1.0, [f"{prefix}_{i + 1}" for i in range(points)],
                        ["space_filling"] * int(points))


def randomized_run_order(n: int, seed: int) -> np.ndarray:
    """A deterministic random permutation of ``range(n)`` (0-based row indices).

    ``numpy.random.default_rng(seed).permutation(n)``: the same (n, seed) always gives the same
    order. Run the design as ``table.iloc[randomized_run_order(len(table), seed)]``.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
        raise UserError(f"number of runs n = {n!r} must be an integer >= 0")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise UserError(f"seed = {seed!r} must be an integer >= 0")
    return np.random.default_rng(int(seed)).permutation(int(n))


@dataclass(frozen=True)
class Design:
    """A design loaded from a YAML file (see the module docstring)."""

    path: Path
    design: str
    factors: list[Factor]
    center_points: int = 0
    seed: int | None = None
    configurations: list[Path] = field(default_factory=list)
    #: Number of points of a space-filling design (latin_hypercube, sobol); else 0.
    points: int = 0
    #: Optimisation goals (``oopdrake optimize``; :mod:`oopdrake.doe.goals`).
    goals: list[Goal] = field(default_factory=list)

    @property
    def n_runs(self) -> int:
        """Runs per configuration."""
        return len(self.points_table())

    def points_table(self) -> pd.DataFrame:
        """The design's run table in standard order (no run order column)."""
        if self.design == "full_factorial":
            return full_factorial(self.factors, self.center_points)
        if self.design == "face_centered_ccd":
            return face_centered_ccd(self.factors, self.center_points)
        if self.design == "box_behnken":
            return box_behnken(self.factors, self.center_points)
        return space_filling(self.factors, self.design, self.points, self.seed)

    def factor(self, key: str) -> Factor:
        """The factor with this key."""
        for f in self.factors:
            if f.key == key:
                return f
        raise UserError(f"{self.path}: no factor {key!r} (factors: {self.keys()})")

    def keys(self) -> str:
        """Comma-separated factor keys."""
        return ", ".join(f.key for f in self.factors)

    def levels(self) -> dict[str, tuple[float, float]]:
        """``{key: (low, high)}``, the form :func:`oopdrake.doe.analysis.fit_response` takes."""
        return {f.key: (f.low, f.high) for f in self.factors}

    def run_order(self, n_runs: int | None = None) -> np.ndarray:
        """0-based row order in which to run the table (standard order when seed is None);
        ``n_runs``: the table's length when the caller has it."""
        n = self.n_runs if n_runs is None else n_runs
        return np.arange(n) if self.seed is None else randomized_run_order(n, self.seed)

    def table(self) -> pd.DataFrame:
        """The run table in standard order plus a 1-based ``run_order`` column."""
        table = self.points_table()
        position = np.empty(len(table), dtype=int)
        position[self.run_order(len(table))] = np.arange(1, len(table) + 1)
        table.insert(1, "run_order", position)
        return table


# ----------------------------------------------------------------------------- YAML loading


def _nonneg_int(path: Path, where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise UserError(f"{path}: {where} = {value!r} must be an integer >= 0")
    return value


def _read_yaml(path: Path) -> Any:
    if not path.exists():
        raise UserError(f"{path}: design file not found")
    if path.is_dir():
        raise UserError(f"{path}: is a directory, expected a design YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read the design file ({exc.strerror or exc})") from None
    return load_yaml(text, str(path))


def _parse_factor(
    path: Path,
    key: Any,
    spec: Any,
    validate_field: Callable[[str], None] | None,
) -> Factor:
    if not isinstance(key, str) or not _FACTOR_KEY.match(key):
        raise UserError(
            f"{path}: factors: key {key!r} is not allowed; factor keys are single capital "
            "letters A-Z"
        )
    where = f"factors.{key}"
    if not isinstance(spec, dict):
        raise UserError(
            f"{path}: {where} is a {type(spec).__name__}; expected a mapping with keys "
            f"{', '.join(_FACTOR_KEYS)} (field, low, high required)"
        )
    unknown = [str(k) for k in spec if k not in _FACTOR_KEYS]
    if unknown:
        raise UserError(
            f"{path}: {where}: unknown key(s) {', '.join(unknown)}; allowed: "
            f"{', '.join(_FACTOR_KEYS)}"
        )
    for required in ("field", "low", "high"):
        if required not in spec:
            raise UserError(f"{path}: {where}.{required} is missing (required: field, low, high)")
    field_path = spec["field"]
    if not isinstance(field_path, str) or not field_path.strip():
        raise UserError(
            f"{path}: {where}.field = {field_path!r} must be a non-empty scenario field path "
            "such as airbag.strap_length_m"
        )
    field_path = field_path.strip()
    low = finite_number(path, f"{where}.low", spec["low"])
    high = finite_number(path, f"{where}.high", spec["high"])
    if low == high:
        raise UserError(
            f"{path}: {where} ({field_path}): low == high == {low:g}; the two levels must differ"
        )
    text = {}
    for attr in ("name", "unit"):
        value = spec.get(attr, "")
        if value is None:
            value = ""
        if not isinstance(value, str | int | float) or isinstance(value, bool):
            raise UserError(f"{path}: {where}.{attr} must be a string")
        text[attr] = str(value)
    if validate_field is not None:
        try:
            validate_field(field_path)
        except (UserError, KeyError, ValueError, AttributeError) as exc:
            detail = exc.args[0] if exc.args else type(exc).__name__
            raise UserError(f"{path}: {where}.field = {field_path!r}: {detail}") from None
    return Factor(key, field_path, low, high, name=text["name"], unit=text["unit"])


def _resolve_configuration(path: Path, index: int, entry: Any) -> Path:
    where = f"configurations[{index}]"
    if not isinstance(entry, str) or not entry.strip():
        raise UserError(f"{path}: {where} = {entry!r} must be a scenario file path (a string)")
    candidate = Path(entry.strip()).expanduser()
    if candidate.is_absolute():
        tried = [candidate]
    else:
        tried = [Path.cwd() / candidate, path.resolve().parent / candidate]
    for option in tried:
        if option.is_file():
            return option
    looked = " or ".join(str(t) for t in dict.fromkeys(tried))
    raise UserError(f"{path}: {where}: scenario file {entry!r} not found (looked for {looked})")


def load_design(
    path: str | Path,
    validate_field: Callable[[str], None] | None = None,
) -> Design:
    """Read and check a design YAML file; every mistake is a one-line :class:`UserError`.

    ``validate_field(field)`` (optional) is called for each factor's ``field`` and should raise
    (UserError/KeyError/ValueError) if the scenario has no such field; its message is prefixed
    with the file and factor. Relative configuration paths resolve against the current working
    directory first, then the design file's folder.
    """
    path = Path(path)
    data = _read_yaml(path)
    if data is None:
        raise UserError(
            f"{path}: the file is empty; expected a mapping with keys {', '.join(_TOP_KEYS)}"
        )
    if not isinstance(data, dict):
        raise UserError(
            f"{path}: the top level is a {type(data).__name__}; expected a mapping with keys "
            f"{', '.join(_TOP_KEYS)}"
        )
    unknown = [str(k) for k in data if k not in _TOP_KEYS]
    if unknown:
        raise UserError(
            f"{path}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_TOP_KEYS)}"
        )

    design_type = data.get("design", "full_factorial")
    if design_type not in DESIGN_TYPES:
        raise UserError(
            f"{path}: design = {design_type!r} is not supported; allowed: "
            f"{', '.join(DESIGN_TYPES)}"
        )
    center_points = _nonneg_int(path, "center_points",
                                data.get("center_points", DEFAULT_CENTER_POINTS[design_type]))
    seed = data.get("seed")
    if seed is not None:
        seed = _nonneg_int(path, "seed", seed)
    points = 0
    if design_type in SPACE_FILLING:
        if "points" not in data:
            raise UserError(f"{path}: points is missing; design {design_type} needs the number "
                            "of points (an integer >= the number of factors + 1)")
        points = _nonneg_int(path, "points", data["points"])
        if "center_points" in data:
            raise UserError(f"{path}: center_points does not apply to design {design_type}")
    elif "points" in data:
        raise UserError(f"{path}: points applies only to designs {', '.join(SPACE_FILLING)}")

    if "factors" not in data:
        raise UserError(f"{path}: factors is missing; give a mapping such as A: {{field: ...}}")
    raw_factors = data["factors"]
    if not isinstance(raw_factors, dict):
        kind = "empty" if raw_factors is None else f"a {type(raw_factors).__name__}"
        raise UserError(
            f"{path}: factors is {kind}; expected a mapping of factor keys (A, B, ...) to "
            "{field, low, high[, name, unit]}"
        )
    if not raw_factors:
        raise UserError(f"{path}: factors is empty; a full factorial needs at least one factor")
    if len(raw_factors) > _MAX_FACTORS:
        raise UserError(
            f"{path}: factors: {len(raw_factors)} factors, at most {_MAX_FACTORS} are supported"
        )
    factors = [_parse_factor(path, k, v, validate_field) for k, v in raw_factors.items()]
    fields = [f.field for f in factors]
    for f in factors:
        if fields.count(f.field) > 1:
            others = [g.key for g in factors if g.field == f.field]
            raise UserError(
                f"{path}: factors {', '.join(others)} all set field {f.field!r}; each factor "
                "must set a different field"
            )

    raw_configs = data.get("configurations", [])
    if raw_configs is None:
        raw_configs = []
    if not isinstance(raw_configs, list):
        raise UserError(
            f"{path}: configurations is a {type(raw_configs).__name__}; expected a list of "
            "scenario file paths"
        )
    configurations = [_resolve_configuration(path, i, c) for i, c in enumerate(raw_configs)]
    goals = parse_goals(path, data.get("goals"))
    names = [Path(c).stem for c in configurations]
    for i, goal in enumerate(goals):
        unknown = [c for c in goal.configurations or () if c not in names]
        if unknown:
            raise UserError(f"{path}: goals[{i}].configurations: {', '.join(unknown)} is not a "
                            f"configuration of this design; allowed: {', '.join(names) or 'none'}")
    design = Design(
        path=path,
        design=design_type,
        factors=factors,
        center_points=center_points,
        seed=seed,
        configurations=configurations,
        points=points,
        goals=goals,
    )
    try:
        design.points_table()
    except UserError as exc:
        raise UserError(f"{path}: {exc}") from None
    return design
