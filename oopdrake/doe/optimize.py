"""Numerical optimisation on fitted response surfaces (Design-Expert style), no Drake.

Each goal's response is fitted per configuration (:func:`oopdrake.doe.rsm.fit_one`: the
model the fit summary suggests for a response-surface design, the saturated model of a 2^k),
the goals' desirabilities are combined into D (:mod:`oopdrake.doe.goals`) and D is maximised
over the factor ranges with ``scipy.optimize.differential_evolution`` (seeded: the same batch
gives the same optimum), then polished. Prediction intervals at the optimum come from
statsmodels' ``get_prediction`` on the fitted model; confirmation runs (simulating the
optimum, :mod:`oopdrake.doe.commands`) are judged against them. A goal with ``transform: ln``
is fitted on the log of its response (:class:`Surface`); a goal limited to some
``configurations`` is fitted and judged only there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from oopdrake.doe.analysis import FitResult
from oopdrake.doe.design import Factor
from oopdrake.doe.goals import Goal, desirability, overall_desirability, worst
from oopdrake.doe.rsm import fit_one, prediction_interval
from oopdrake.errors import UserError

__all__ = ["Optimum", "Surface", "fit_goal_surfaces", "inside_interval", "optimize",
           "prediction_interval"]


@dataclass(frozen=True)
class Surface:
    """A fitted response surface, on the response itself or on its natural log."""

    fit: FitResult
    transform: str = "none"

    def _back(self, y: float) -> float:
        return float(np.exp(y)) if self.transform == "ln" else float(y)

    def predict(self, levels: Mapping[str, float]) -> float:
        """The response predicted at ``levels`` (actual units), transformed back."""
        return self._back(float(self.fit.predict(levels)))

    def interval(self, levels: Mapping[str, float]) -> list[float] | None:
        """The 95 % prediction interval at ``levels``, transformed back (the log's interval
        mapped through exp: asymmetric about the prediction, always positive)."""
        band = prediction_interval(self.fit, levels)
        return None if band is None else [self._back(band[0]), self._back(band[1])]


@dataclass
class Optimum:
    """The best design point found: actual factor levels, D, predictions per configuration."""

    levels: dict[str, float]
    objective: float
    predicted: dict[str, dict[str, float]]
    interval: dict[str, dict[str, list[float] | None]] = field(default_factory=dict)
    desirabilities: list[dict] = field(default_factory=list)


def fit_goal_surfaces(runs: pd.DataFrame, factors: Sequence[Factor], goals: Sequence[Goal],
                      design: str) -> dict[str, dict[str, Surface]]:
    """``{config: {response: surface}}`` for every goal's response in every configuration the
    goal judges."""
    if not goals:
        raise UserError("no goals: add 'goals:' to the design file (see oopdrake/doe/goals.py)")
    transforms: dict[str, str] = {}
    for g in goals:
        if transforms.setdefault(g.response, g.transform) != g.transform:
            raise UserError(f"goals on {g.response} ask for different transforms "
                            f"({transforms[g.response]}, {g.transform}); give them one")
    configs = list(dict.fromkeys(runs["config"]))
    for g in goals:
        unknown = [c for c in g.configurations or () if c not in configs]
        if unknown:
            raise UserError(f"goal on {g.response}: configuration(s) {', '.join(unknown)} not "
                            f"in the batch ({', '.join(configs)})")
    surfaces: dict[str, dict[str, Surface]] = {}
    for config in configs:
        ok = runs[(runs["config"] == config) & (runs["status"] == "ok")]
        surfaces[config] = {}
        for response in dict.fromkeys(g.response for g in goals if g.applies_to(config)):
            if response not in runs.columns:
                metrics = [c for c in runs.columns if c.startswith(("iarv_pct_", "max_", "bag_"))]
                raise UserError(f"goal response {response!r} is not a column of runs.csv (for "
                                f"instance: {', '.join(metrics[:6])})")
            transform = transforms[response]
            data = ok
            if transform == "ln":
                values = pd.to_numeric(ok[response], errors="coerce")
                bad = ok.loc[values.notna() & ~(values > 0), "label"].astype(str).tolist()
                if bad:
                    raise UserError(f"configuration {config}: goal on {response} with "
                                    f"transform ln needs values > 0; run(s) {', '.join(bad)} "
                                    "are not")
                data = ok.copy()
                data[response] = np.log(values)
            fit = fit_one(data, factors, response, design)
            if fit.result is None:
                raise UserError(f"configuration {config}: {response} cannot be fitted "
                                f"({fit.reason})")
            surfaces[config][response] = Surface(fit.result, transform)
    return surfaces


def _search(loss, factors: Sequence[Factor], seed: int) -> np.ndarray:
    """The minimiser of ``loss`` over the factor box (differential evolution, polished)."""
    from scipy.optimize import differential_evolution

    result = differential_evolution(loss, [(f.low, f.high) for f in factors], seed=seed,
                                    tol=1e-12, atol=1e-12, maxiter=400, popsize=30,
                                    polish=True)
    return np.clip(result.x, [f.low for f in factors], [f.high for f in factors])


def _limits(goal: Goal, runs: pd.DataFrame, predicted_at, factors: Sequence[Factor],
            seed: int) -> Goal:
    """The goal with its missing limits set: the far end of a ramp is the worst value the runs
    show, the near end the best the fitted surface reaches in the ranges (Derringer–Suich
    with the observed range would call every prediction beyond the best run fully desirable,
    a plateau on which the search stops anywhere)."""
    judged_runs = runs[(runs["status"] == "ok") & runs["config"].map(goal.applies_to)]
    values = pd.to_numeric(judged_runs[goal.response], errors="coerce")
    values = values[np.isfinite(values)]
    if values.empty:
        raise UserError(f"goal response {goal.response!r} has no finite value in runs.csv")
    low, high = float(values.min()), float(values.max())
    if (goal.goal == "minimize" and goal.low is None) or (
            goal.goal == "maximize" and goal.high is None):
        sign = 1.0 if goal.goal == "minimize" else -1.0

        def judged(x: np.ndarray) -> float:
            values = [p[goal.response] for c, p in predicted_at(x).items()
                      if goal.applies_to(c)]
            return sign * (worst(goal, values) if goal.over == "worst"
                           else (min(values) if sign > 0 else max(values)))

        best = sign * judged(_search(judged, factors, seed))
        low, high = (min(low, best), high) if sign > 0 else (low, max(high, best))
    if high <= low:
        high = low + max(abs(low), 1.0) * 1e-9
    return goal.with_limits(low, high)


def _parts(goals: Sequence[Goal], predicted: Mapping[str, Mapping[str, float]]
           ) -> list[dict]:
    """Every desirability of a candidate: goal, configuration (or worst), value, d."""
    out = []
    for goal in goals:
        values = {c: p[goal.response] for c, p in predicted.items() if goal.applies_to(c)}
        if goal.over == "worst":
            y = worst(goal, list(values.values()))
            out.append({"response": goal.response, "config": "worst", "value": y,
                        "d": float(desirability(goal, y)), "importance": goal.importance})
        else:
            out += [{"response": goal.response, "config": c, "value": v,
                     "d": float(desirability(goal, v)), "importance": goal.importance}
                    for c, v in values.items()]
    return out


def optimize(runs: pd.DataFrame, factors: Sequence[Factor], goals: Sequence[Goal],
             design: str, seed: int = 0) -> Optimum:
    """Maximise the overall desirability over the factor ranges."""
    surfaces = fit_goal_surfaces(runs, factors, goals, design)
    keys = [f.key for f in factors]

    def predicted_at(x: np.ndarray) -> dict[str, dict[str, float]]:
        levels = dict(zip(keys, x, strict=True))
        return {c: {r: surface.predict(levels) for r, surface in fits.items()}
                for c, fits in surfaces.items()}

    goals = [_limits(g, runs, predicted_at, factors, seed) for g in goals]

    def loss(x: np.ndarray) -> float:
        parts = _parts(goals, predicted_at(x))
        d = overall_desirability([(p["d"], p["importance"]) for p in parts])
        # where D = 0 (a goal out of its range) lead the search towards the feasible points:
        # the mean desirability still grows as more goals are met
        return -(d + 1e-3 * float(np.mean([p["d"] for p in parts])))

    x = _search(loss, factors, seed)
    predicted = predicted_at(x)
    parts = _parts(goals, predicted)
    levels = {k: float(v) for k, v in zip(keys, x, strict=True)}
    interval = {c: {r: surface.interval(levels) for r, surface in fits.items()}
                for c, fits in surfaces.items()}
    return Optimum(levels, overall_desirability([(p["d"], p["importance"]) for p in parts]),
                   predicted, interval, parts)


def inside_interval(band: Sequence[float] | None, value: float | None) -> bool | None:
    """Whether a confirmation run's ``value`` lies in its prediction interval ``band``
    (None when either is missing)."""
    if band is None or value is None:
        return None
    return band[0] <= value <= band[1]
