"""Lenth's (1989) pseudo standard error and margins of error of unreplicated effects, no Drake.

PSE from the effects of the full factorial model (the effects a half-normal plot shows),
ME = t(1-alpha/2, d) PSE and SME = t(gamma, d) PSE with d = m/3 and
gamma = (1 + (1-alpha)^(1/m))/2, as in Lenth (1989) and Design-Expert.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from oopdrake.errors import UserError

__all__ = ["LenthResult", "finite_or_none", "lenth"]


def finite_or_none(x: Any) -> float | None:
    """float(x) if finite, else None (the JSON-safe representation of undefined)."""
    if x is None:
        return None
    try:
        value = float(x)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


@dataclass(frozen=True)
class LenthResult:
    """Lenth's pseudo standard error and margins of error of a set of m effects."""

    pse: float | None
    me: float | None
    sme: float | None
    n_effects: int
    df: float | None
    alpha: float
    t_crit: float | None = None
    t_simultaneous: float | None = None
    t_bonferroni: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: pse, me, sme, n_effects, df, alpha."""
        return {
            "pse": finite_or_none(self.pse),
            "me": finite_or_none(self.me),
            "sme": finite_or_none(self.sme),
            "n_effects": self.n_effects,
            "df": finite_or_none(self.df),
            "alpha": self.alpha,
        }


def lenth(effects: Sequence[float], alpha: float = 0.05) -> LenthResult:
    """Lenth (1989) PSE, ME and SME of ``effects`` (m >= 3 needed; otherwise all None).

    s0 = 1.5 median|c|; PSE = 1.5 median{|c| : |c| < 2.5 s0}; d = m/3;
    ME = t(1-alpha/2, d) PSE; SME = t(gamma, d) PSE, gamma = (1 + (1-alpha)^(1/m))/2.
    ``t_bonferroni`` = t(1 - alpha/(2m), d) is the Bonferroni limit Design-Expert draws on its
    Pareto chart.
    """
    if not 0.0 < alpha < 1.0:
        raise UserError(f"alpha = {alpha} must be between 0 and 1")
    c = np.abs(np.asarray(effects, dtype=float))
    m = int(c.size)
    if m < 3 or not np.all(np.isfinite(c)):
        return LenthResult(None, None, None, m, None, alpha)
    s0 = 1.5 * float(np.median(c))
    kept = c[c < 2.5 * s0]
    pse = 1.5 * float(np.median(kept)) if kept.size else 0.0
    d = m / 3.0
    t_crit = float(stats.t.ppf(1.0 - alpha / 2.0, d))
    gamma = 0.5 * (1.0 + (1.0 - alpha) ** (1.0 / m))
    t_sim = float(stats.t.ppf(gamma, d))
    t_bonf = float(stats.t.ppf(1.0 - alpha / (2.0 * m), d))
    return LenthResult(pse, t_crit * pse, t_sim * pse, m, d, alpha, t_crit, t_sim, t_bonf)
