"""Response-surface model selection: Design-Expert's fit summary (linear, 2FI, quadratic).

For each model order the fit summary gives the sequential F test of the terms the order adds
(extra sum of squares over the previous order, against the larger model's residual mean
square), R², adjusted R², predicted R² and PRESS (the leave-one-out prediction error sum of
squares). The simulator is deterministic: replicated runs repeat a number, so there is no pure
error and no lack-of-fit test. The suggested model is the estimable one with the smallest PRESS,
which judges each order by how well it predicts the runs it was not fitted to. No Drake here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from oopdrake.doe.analysis import FitResult, fit_response
from oopdrake.doe.design import Factor
from oopdrake.doe.terms import MODEL_ORDERS, hierarchical_closure, term_factors
from oopdrake.errors import UserError

__all__ = ["FIT_SUMMARY_NOTE", "Diagnostics", "ModelOrder", "ResponseFit", "backward_elimination",
           "diagnostics", "fit_one", "fit_summary", "fit_summary_table", "format_fit_summary",
           "ols_of", "prediction_interval"]


@dataclass(frozen=True)
class ModelOrder:
    """One line of the fit summary (None where a statistic is undefined or not estimable)."""

    order: str
    n_coefficients: int
    estimable: bool
    residual_df: int | None = None
    sequential_f: float | None = None
    sequential_p: float | None = None
    r_squared: float | None = None
    adj_r_squared: float | None = None
    pred_r_squared: float | None = None
    press: float | None = None
    suggested: bool = False

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return dict(self.__dict__)


def _sse(fit: FitResult) -> float:
    data = fit.data
    residual = data[fit.response].to_numpy() - np.asarray(
        fit.predict({k: data[k].to_numpy() for k in fit.keys}), dtype=float)
    return float(np.sum(residual**2))


def fit_summary(runs: pd.DataFrame, factors: Mapping[str, tuple[float, float]],
                response: str) -> list[ModelOrder]:
    """The fit summary of ``response``: one :class:`ModelOrder` per order in MODEL_ORDERS."""
    rows: list[ModelOrder] = []
    previous: tuple[float, int] | None = None  # (SSE, coefficients) of the last estimable order
    for order in MODEL_ORDERS:
        try:
            fit = fit_response(runs, factors, response, order)
        except UserError:
            rows.append(ModelOrder(order, 0, False))
            continue
        p = len(fit.terms) + 1
        sse = _sse(fit)
        ss_tot = float(np.sum((fit.data[response] - fit.data[response].mean()) ** 2))
        f = pval = None
        if previous is not None and fit.residual_df > 0 and sse > 0:
            extra_ss, extra_df = max(previous[0] - sse, 0.0), p - previous[1]
            f = (extra_ss / extra_df) / (sse / fit.residual_df)
            pval = float(stats.f.sf(f, extra_df, fit.residual_df))
        press = None
        if fit.pred_r_squared is not None and ss_tot > 0:
            press = (1.0 - fit.pred_r_squared) * ss_tot
        rows.append(ModelOrder(order, p, True, fit.residual_df, f, pval, fit.r_squared,
                               fit.adj_r_squared, fit.pred_r_squared, press))
        previous = (sse, p)
    candidates = [r for r in rows if r.press is not None]
    if candidates:
        best = min(candidates, key=lambda r: r.press)
        rows = [ModelOrder(**{**r.__dict__, "suggested": r is best}) for r in rows]
    return rows


#: What the fit summary compares and how it suggests a model (the CLI and the report say it so).
FIT_SUMMARY_NOTE = ("Sequential F tests the terms each model order adds. The simulator is "
                    "deterministic: repeated runs give the same number, so there is no pure "
                    "error and no lack-of-fit test; the suggested model has the smallest PRESS "
                    "(the leave-one-out prediction error).")


def fit_summary_table(rows: list[ModelOrder], unicode: bool = True
                      ) -> tuple[list[str], list[list[str]]]:
    """The fit summary as a header and rows of text (one rendering for CLI and report)."""
    r2 = "R²" if unicode else "R^2"

    def num(x: float | None, fmt: str = ".4g") -> str:
        return "n/a" if x is None or not math.isfinite(x) else format(x, fmt)

    header = ["model", "coefficients", "residual df", "sequential F", "sequential p", r2,
              f"adjusted {r2}", f"predicted {r2}", "PRESS", ""]
    body = []
    for r in rows:
        if not r.estimable:
            body.append([r.order, "aliased", "", "", "", "", "", "", "", ""])
            continue
        body.append([r.order, str(r.n_coefficients), str(r.residual_df), num(r.sequential_f),
                     num(r.sequential_p, ".3g"), num(r.r_squared), num(r.adj_r_squared),
                     num(r.pred_r_squared), num(r.press), "suggested" if r.suggested else ""])
    return header, body


def format_fit_summary(response: str, rows: list[ModelOrder], unicode: bool = True) -> str:
    """The fit summary as text for the CLI (the table of :func:`fit_summary_table`)."""
    header, body = fit_summary_table(rows, unicode)
    widths = [max(len(row[i]) for row in [header, *body]) for i in range(len(header))]
    lines = [f"Fit summary of {response}:"]
    for row in [header, *body]:
        lines.append("  " + "  ".join(cell.rjust(w) if i else cell.ljust(w)
                                      for i, (cell, w) in enumerate(zip(row, widths,
                                                                        strict=True))).rstrip())
    lines.append(FIT_SUMMARY_NOTE)
    return "\n".join(lines)


@dataclass
class ResponseFit:
    """One response of one configuration: the fit, or why there is none."""

    response: str
    result: FitResult | None
    reason: str = ""
    notes: list[str] = field(default_factory=list)
    #: The fit summary (linear / 2FI / quadratic) of a response-surface design, else empty.
    orders: list[ModelOrder] = field(default_factory=list)


def fit_one(ok_runs: pd.DataFrame, factors: Sequence[Factor], response: str,
            design: str = "full_factorial") -> ResponseFit:
    """Fit of ``response`` on the runs with a finite value, if they can estimate it: the
    saturated model of a two-level factorial, or for any other design the model its fit
    summary suggests (smallest PRESS among linear, 2FI and quadratic)."""
    values = pd.to_numeric(ok_runs[response], errors="coerce").to_numpy(dtype=float)
    finite = np.isfinite(values)
    notes = []
    if not finite.any():
        return ResponseFit(response, None, "no run has a finite value")
    if not finite.all():
        missing = ", ".join(ok_runs.loc[~finite, "label"].astype(str))
        notes.append(f"no value (NaN) in run(s) {missing}; fitted on the {int(finite.sum())} "
                     "other runs if they can estimate the model")
    used = ok_runs.loc[finite].copy()
    used[response] = values[finite]
    y = values[finite]
    if float(np.ptp(y)) <= 1e-12 * max(float(np.max(np.abs(y))), 1e-300):
        return ResponseFit(response, None, f"constant over the design ({y[0]:.6g}): no "
                           "effect to estimate", notes)
    levels = {f.key: (f.low, f.high) for f in factors}
    orders: list[ModelOrder] = []
    terms = None
    if design != "full_factorial":
        orders = fit_summary(used, levels, response)
        terms = next((r.order for r in orders if r.suggested), "linear")
    try:
        result = fit_response(used, levels, response, terms)
    except UserError as exc:
        return ResponseFit(response, None, f"the {len(used)} runs with a value cannot estimate "
                           f"the {terms or 'saturated'} model ({exc})", notes)
    except Exception as exc:  # noqa: BLE001 - the report must not crash on one response
        return ResponseFit(response, None, f"fit failed: {type(exc).__name__}: {exc}", notes)
    return ResponseFit(response, result, "", notes, orders)


def _design_matrix(fit: FitResult, coded: Mapping[str, np.ndarray]) -> np.ndarray:
    """The model matrix (intercept first, then ``fit.terms``) at coded factor values."""
    n = len(next(iter(coded.values())))
    columns = [np.ones(n)]
    for term in fit.terms:
        columns.append(np.prod([np.asarray(coded[p], float) for p in term_factors(term)],
                               axis=0))
    return np.column_stack(columns)


def ols_of(fit: FitResult):
    """The statsmodels OLS results of a fit (coded factors), for influence and prediction."""
    import statsmodels.api as sm

    data = fit.data
    coded = fit.coded_levels({k: data[k].to_numpy() for k in fit.keys})
    return sm.OLS(data[fit.response].to_numpy(float), _design_matrix(fit, coded)).fit()


@dataclass(frozen=True)
class Diagnostics:
    """Per-run residual diagnostics of a fit (statsmodels ``OLSInfluence``)."""

    predicted: np.ndarray
    residual: np.ndarray
    studentized: np.ndarray  #: externally studentized residuals
    leverage: np.ndarray  #: diagonal of the hat matrix
    cooks_distance: np.ndarray


def diagnostics(fit: FitResult) -> Diagnostics:
    """Residuals, externally studentized residuals, leverage and Cook's distance of every run;
    UserError without residual degrees of freedom (a saturated fit has no residuals)."""
    from statsmodels.stats.outliers_influence import OLSInfluence

    if fit.residual_df <= 0:
        raise UserError(f"{fit.response}: no residual degrees of freedom, no diagnostics")
    ols = ols_of(fit)
    influence = OLSInfluence(ols)
    with np.errstate(all="ignore"):
        return Diagnostics(np.asarray(ols.fittedvalues), np.asarray(ols.resid),
                           np.asarray(influence.resid_studentized_external),
                           np.asarray(influence.hat_matrix_diag),
                           np.asarray(influence.cooks_distance[0]))


def backward_elimination(runs: pd.DataFrame, factors: Mapping[str, tuple[float, float]],
                         response: str, start: str = "quadratic",
                         alpha_out: float = 0.1) -> FitResult:
    """Backward elimination that keeps hierarchy (Design-Expert's "backward", α out 0.1):
    from the ``start`` model, drop the term with the largest p-value above ``alpha_out`` among
    the terms no other term needs, refit, and repeat until every removable term is below it."""
    fit = fit_response(runs, factors, response, start)
    keys = list(factors)
    while fit.residual_df > 0:
        needed = set()
        for term in fit.terms:
            needed.update(t for t in hierarchical_closure([term], keys) if t != term)
        removable = [e for e in fit.effects if e.term not in needed and e.p_value is not None]
        worst = max(removable, key=lambda e: e.p_value, default=None)
        if worst is None or worst.p_value <= alpha_out:
            break
        terms = [t for t in fit.terms if t != worst.term]
        fit = fit_response(runs, factors, response, " + ".join(terms) if terms else "1")
    return fit


def prediction_interval(fit: FitResult, levels: Mapping[str, float],
                        alpha: float = 0.05) -> list[float] | None:
    """The (1 − alpha) prediction interval of one new run at ``levels`` (actual units), from
    statsmodels' ``get_prediction``; None without residual degrees of freedom."""
    if fit.residual_df <= 0:
        return None
    ols = ols_of(fit)
    point = fit.coded_levels({k: np.atleast_1d(v) for k, v in levels.items()})
    frame = ols.get_prediction(_design_matrix(fit, point)).summary_frame(alpha=alpha)
    low, high = float(frame["obs_ci_lower"].iloc[0]), float(frame["obs_ci_upper"].iloc[0])
    return [low, high] if math.isfinite(low) and math.isfinite(high) else None
