"""Optimisation goals and Derringer–Suich desirability (Design-Expert's numerical optimisation).

A design file may list ``goals``; each names a response, what is wanted of it and how the
configurations of the batch combine::

    goals:
      - {response: max_iarv_pct, goal: minimize, over: worst}
      - {response: bag_in_place_fraction_35ms, goal: maximize, low: 0.90, high: 0.95, over: each,
         configurations: [vehicle_empty_seat]}

``goal``: ``minimize`` / ``maximize`` (``low`` … ``high`` is the ramp from desirable to not; by
default the range the batch's runs span), ``target`` (``target`` with ``low`` and ``high`` the
acceptable ends) or ``in_range`` (1 inside ``low`` … ``high``, 0 outside). ``weight`` (> 0,
default 1) bends the ramp (Derringer & Suich 1980: d = ((U − y) / (U − L))^weight for a
minimum), ``importance`` (1–5, default 3) weights the goal in the overall desirability
D = (Π dᵢ^rᵢ)^(1/Σrᵢ). ``over``: ``worst`` judges the worst configuration (the largest value
for a minimum, the smallest for a maximum, the one farthest out for a range or target),
``each`` makes one desirability per configuration. ``configurations`` (a list of configuration
names, the scenario files' stems; default all) limits a goal to some configurations: the bag's
deployment in the empty vehicle, say, while the injury goal judges the occupants.
``transform: ln`` fits the natural log of the response (Design-Expert's "Natural Log"
transform): a response that spans orders of magnitude over the design, or must stay positive,
such as a %IARV, is then modelled multiplicatively; predictions and prediction intervals are
transformed back. No Drake here.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from oopdrake.errors import UserError
from oopdrake.yamltext import finite_number

__all__ = ["GOALS", "TRANSFORMS", "Goal", "desirability", "overall_desirability", "parse_goals"]

GOALS = ("minimize", "maximize", "target", "in_range")
TRANSFORMS = ("none", "ln")
_OVER = ("worst", "each")
_KEYS = ("response", "goal", "low", "high", "target", "weight", "importance", "over",
         "configurations", "transform")


@dataclass(frozen=True)
class Goal:
    """One response goal (limits None: taken from the batch's runs)."""

    response: str
    goal: str
    low: float | None = None
    high: float | None = None
    target: float | None = None
    weight: float = 1.0
    importance: int = 3
    over: str = "worst"
    #: Names of the configurations the goal judges (None: all of the batch's).
    configurations: tuple[str, ...] | None = None
    #: ``none`` or ``ln``: the response is fitted as is or as its natural log.
    transform: str = "none"

    def with_limits(self, low: float, high: float) -> Goal:
        """A copy whose missing limits are ``low`` / ``high``."""
        return dataclasses.replace(self, low=self.low if self.low is not None else low,
                                   high=self.high if self.high is not None else high)

    def applies_to(self, config: str) -> bool:
        """Whether the goal judges configuration ``config``."""
        return self.configurations is None or config in self.configurations

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        out = dict(self.__dict__)
        if self.configurations is not None:
            out["configurations"] = list(self.configurations)
        return out


def desirability(goal: Goal, y: Any) -> Any:
    """Derringer–Suich desirability of values ``y`` (0 … 1) for a goal with its limits set."""
    y = np.asarray(y, dtype=float)
    lo, hi = goal.low, goal.high
    if lo is None or hi is None:
        raise UserError(f"goal on {goal.response}: low and high must be set")
    if goal.goal == "in_range":
        return np.where((y >= lo) & (y <= hi), 1.0, 0.0)
    if goal.goal == "minimize":
        return np.clip((hi - y) / (hi - lo), 0.0, 1.0) ** goal.weight
    if goal.goal == "maximize":
        return np.clip((y - lo) / (hi - lo), 0.0, 1.0) ** goal.weight
    t = goal.target
    below = np.clip((y - lo) / (t - lo), 0.0, 1.0) if t > lo else (y >= lo).astype(float)
    above = np.clip((hi - y) / (hi - t), 0.0, 1.0) if hi > t else (y <= hi).astype(float)
    return np.where(y <= t, below, above) ** goal.weight


def worst(goal: Goal, values: Sequence[float]) -> float:
    """The configuration value a ``worst`` goal judges."""
    values = [float(v) for v in values]
    if goal.goal == "minimize":
        return max(values)
    if goal.goal == "maximize":
        return min(values)
    return min(values, key=lambda v: float(desirability(goal, v)))


def overall_desirability(parts: Sequence[tuple[float, int]]) -> float:
    """D = (Π dᵢ^rᵢ)^(1/Σrᵢ) of (desirability, importance) pairs; 0 if any dᵢ is 0."""
    if not parts:
        raise UserError("no goals to combine")
    if any(d <= 0.0 for d, _ in parts):
        return 0.0
    total = sum(r for _, r in parts)
    return float(math.exp(sum(r * math.log(d) for d, r in parts) / total))


def parse_goals(path: Path, raw: Any) -> list[Goal]:
    """The ``goals`` list of a design file; every mistake is a one-line UserError."""
    if raw is None:
        return []
    if not isinstance(raw, list):
        raise UserError(f"{path}: goals is a {type(raw).__name__}; expected a list of "
                        "{response, goal, ...} mappings")
    goals = []
    for i, entry in enumerate(raw):
        where = f"goals[{i}]"
        if not isinstance(entry, dict):
            raise UserError(f"{path}: {where} must be a mapping with keys {', '.join(_KEYS)}")
        unknown = [str(k) for k in entry if k not in _KEYS]
        if unknown:
            raise UserError(f"{path}: {where}: unknown key(s) {', '.join(unknown)}; allowed: "
                            f"{', '.join(_KEYS)}")
        response = entry.get("response")
        if not isinstance(response, str) or not response.strip():
            raise UserError(f"{path}: {where}.response must be a response column name")
        goal = entry.get("goal")
        if goal not in GOALS:
            raise UserError(f"{path}: {where}.goal = {goal!r}; allowed: {', '.join(GOALS)}")
        over = entry.get("over", "worst")
        if over not in _OVER:
            raise UserError(f"{path}: {where}.over = {over!r}; allowed: {', '.join(_OVER)}")
        limits = {k: finite_number(path, f"{where}.{k}", entry[k])
                  for k in ("low", "high", "target") if entry.get(k) is not None}
        if goal in ("in_range", "target") and not {"low", "high"} <= set(limits):
            raise UserError(f"{path}: {where}: goal {goal} needs low and high")
        if goal == "target" and "target" not in limits:
            raise UserError(f"{path}: {where}: goal target needs target")
        if "low" in limits and "high" in limits and not limits["low"] < limits["high"]:
            raise UserError(f"{path}: {where}: low = {limits['low']:g} must be below high = "
                            f"{limits['high']:g}")
        if goal == "target" and not limits["low"] <= limits["target"] <= limits["high"]:
            raise UserError(f"{path}: {where}: target must lie between low and high")
        weight = finite_number(path, f"{where}.weight", entry.get("weight", 1.0))
        if not 0.1 <= weight <= 10.0:
            raise UserError(f"{path}: {where}.weight = {weight:g} must be in 0.1 … 10")
        importance = entry.get("importance", 3)
        if isinstance(importance, bool) or importance not in (1, 2, 3, 4, 5):
            raise UserError(f"{path}: {where}.importance = {importance!r} must be 1, 2, 3, 4 "
                            "or 5")
        configurations = entry.get("configurations")
        if configurations is not None and not (
                isinstance(configurations, list) and configurations
                and all(isinstance(c, str) and c.strip() for c in configurations)):
            raise UserError(f"{path}: {where}.configurations must be a non-empty list of "
                            "configuration names (the scenario files' stems)")
        transform = entry.get("transform", "none")
        if transform not in TRANSFORMS:
            raise UserError(f"{path}: {where}.transform = {transform!r}; allowed: "
                            f"{', '.join(TRANSFORMS)}")
        goals.append(Goal(response.strip(), goal, limits.get("low"), limits.get("high"),
                          limits.get("target"), weight, int(importance), over,
                          None if configurations is None
                          else tuple(c.strip() for c in configurations), transform))
    return goals
