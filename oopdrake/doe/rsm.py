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
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from oopdrake.doe.analysis import MODEL_ORDERS, FitResult, fit_response
from oopdrake.errors import UserError

__all__ = ["ModelOrder", "fit_summary", "format_fit_summary"]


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


def format_fit_summary(response: str, rows: list[ModelOrder], unicode: bool = True) -> str:
    """The fit summary as text (the same wording for the CLI and the report)."""
    r2 = "R²" if unicode else "R^2"

    def num(x: float | None, fmt: str = ".4g") -> str:
        return "n/a" if x is None or not math.isfinite(x) else format(x, fmt)

    lines = [f"Fit summary of {response} (sequential F: the terms each order adds):",
             f"  {'model':<10}{'coefs':>6}{'res df':>7}{'F':>10}{'p':>10}{r2:>8}"
             f"{'adj ' + r2:>10}{'pred ' + r2:>10}{'PRESS':>12}"]
    for r in rows:
        if not r.estimable:
            lines.append(f"  {r.order:<10}{'aliased: the runs cannot estimate it':>40}")
            continue
        mark = "  suggested" if r.suggested else ""
        lines.append(f"  {r.order:<10}{r.n_coefficients:>6}{r.residual_df:>7}"
                     f"{num(r.sequential_f):>10}{num(r.sequential_p, '.3g'):>10}"
                     f"{num(r.r_squared):>8}{num(r.adj_r_squared):>10}"
                     f"{num(r.pred_r_squared):>10}{num(r.press):>12}{mark}")
    lines.append("The simulator is deterministic: repeated runs give the same number, so there "
                 "is no pure error and no lack-of-fit test; the suggested model has the "
                 "smallest PRESS (leave-one-out prediction error).")
    return "\n".join(lines)
