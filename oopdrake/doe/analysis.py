"""Regression fits of a run table on coded factors (Design-Expert style), no Drake.

The terms a model may have live in :mod:`oopdrake.doe.terms`, Lenth's method in
:mod:`oopdrake.doe.lenth`, model selection and diagnostics in :mod:`oopdrake.doe.rsm`.

* :func:`fit_response` fits one response by ordinary least squares (statsmodels formula API),
  twice: on coded factors (-1/+1) and on actual factor values. Both fits use the same term list,
  so for a hierarchical model they are the same surface; the actual-units coefficients come from
  fitting the actual values directly, which is how the study prints its equations.
* The default model is the full (saturated for an unreplicated 2^k) model ``A*B*C``. Any other
  term list must be hierarchical (``A:B`` needs ``A`` and ``B``): a non-hierarchical list is a
  :class:`UserError` unless ``add_parents=True``, which adds the missing parent terms.
* Effects: effect = 2 x coded coefficient; sum of squares SS = b^2 / [(X'X)^-1]_jj (the
  partial, "type III" SS; for an orthogonal 2^k it is the textbook contrast SS); % contribution =
  100 SS / corrected total SS.
* Lenth (1989) on the effects of the full factorial model (the effects a half-normal plot shows).
* Statistics that need residual degrees of freedom (standard errors, t, p, adjusted and
  predicted R^2, ANOVA F tests) are ``None`` (printed "n/a") when they are undefined; nothing
  here reports NaN.
"""

from __future__ import annotations

import keyword
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from scipy import stats

from oopdrake.doe.lenth import LenthResult, lenth
from oopdrake.doe.lenth import finite_or_none as _finite
from oopdrake.doe.terms import (
    SQUARE,
    full_terms,
    hierarchical_closure,
    is_square,
    missing_parents,
    model_terms,
    parse_terms,
    quadratic_terms,
    term_factors,
)
from oopdrake.errors import UserError

__all__ = [
    "AnovaRow",
    "Effect",
    "FitResult",
    "LenthResult",
    "fit_reduced",
    "fit_response",
    "format_equation",
    "full_terms",
    "hierarchical_closure",
    "is_square",
    "lenth",
    "missing_parents",
    "model_terms",
    "parse_terms",
    "quadratic_terms",
    "reduced_terms",
    "term_factors",
]

_Y = "_response"
_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_RESERVED = {"Intercept", _Y}


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class Effect:
    """One model term: coded coefficient, effect (= 2 x coefficient) and its statistics."""

    term: str
    coded_coef: float
    effect: float
    sum_sq: float | None
    pct_contribution: float | None
    std_err: float | None = None
    t: float | None = None
    p_value: float | None = None
    t_lenth: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (None for undefined statistics)."""
        return {
            "term": self.term,
            "coded_coef": _finite(self.coded_coef),
            "effect": _finite(self.effect),
            "sum_sq": _finite(self.sum_sq),
            "pct_contribution": _finite(self.pct_contribution),
            "std_err": _finite(self.std_err),
            "t": _finite(self.t),
            "p_value": _finite(self.p_value),
            "t_lenth": _finite(self.t_lenth),
        }


@dataclass(frozen=True)
class AnovaRow:
    """One ANOVA line (``F``/``p`` None where no test applies)."""

    source: str
    sum_sq: float
    df: int
    mean_sq: float | None
    f: float | None
    p_value: float | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "source": self.source,
            "sum_sq": _finite(self.sum_sq),
            "df": self.df,
            "mean_sq": _finite(self.mean_sq),
            "f": _finite(self.f),
            "p_value": _finite(self.p_value),
        }


@dataclass
class FitResult:
    """Coded and actual-units fits of one response (see :func:`fit_response`)."""

    response: str
    factors: dict[str, tuple[float, float]]
    terms: list[str]
    coded: dict[str, float]
    actual: dict[str, float]
    r_squared: float | None
    adj_r_squared: float | None
    pred_r_squared: float | None
    residual_df: int
    n_runs: int
    effects: list[Effect]
    screening: list[Effect]
    lenth: LenthResult
    anova: list[AnovaRow] | None
    data: pd.DataFrame = field(repr=False)

    @property
    def keys(self) -> list[str]:
        """Factor keys in order."""
        return list(self.factors)

    @property
    def formula(self) -> str:
        """The fitted model, e.g. ``peak_rib_mm ~ A + B + A:B``."""
        return f"{self.response} ~ {' + '.join(self.terms) if self.terms else '1'}"

    def coded_levels(self, levels: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """Actual factor values -> coded; factors not given sit at their centre (0)."""
        unknown = [k for k in levels if k not in self.factors]
        if unknown:
            raise UserError(
                f"unknown factor(s) {', '.join(unknown)}; factors: {', '.join(self.factors)}"
            )
        out = {}
        for key, (low, high) in self.factors.items():
            value = levels.get(key, 0.5 * (low + high))
            out[key] = (np.asarray(value, dtype=float) - 0.5 * (low + high)) / (
                0.5 * (high - low)
            )
        return out

    def predict(self, levels: Mapping[str, Any] | None = None) -> Any:
        """Predicted response at actual factor values (scalars or broadcastable arrays)."""
        coded = self.coded_levels(levels or {})
        total: Any = self.coded["Intercept"]
        for term in self.terms:
            value: Any = self.coded[term]
            for part in term_factors(term):
                value = value * coded[part]
            total = total + value
        return total

    def equation(self, kind: str = "actual", sig: int = 4, unicode: bool = True) -> str:
        """``response = b0 + b1·A ...`` in ``actual`` or ``coded`` units."""
        if kind not in ("actual", "coded"):
            raise UserError(f"equation kind {kind!r}: allowed actual, coded")
        coefs = self.actual if kind == "actual" else self.coded
        return format_equation(self.response, coefs, sig=sig, unicode=unicode)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable summary (no NaN: undefined values are None)."""
        return {
            "response": self.response,
            "terms": list(self.terms),
            "formula": self.formula,
            "factors": {k: [float(lo), float(hi)] for k, (lo, hi) in self.factors.items()},
            "n_runs": self.n_runs,
            "coded": {k: _finite(v) for k, v in self.coded.items()},
            "actual": {k: _finite(v) for k, v in self.actual.items()},
            "r_squared": _finite(self.r_squared),
            "adj_r_squared": _finite(self.adj_r_squared),
            "pred_r_squared": _finite(self.pred_r_squared),
            "residual_df": self.residual_df,
            "effects": [e.to_dict() for e in self.effects],
            "lenth": self.lenth.to_dict(),
            "anova": None if self.anova is None else [r.to_dict() for r in self.anova],
        }

    def summary(self, unicode: bool = True, sig: int = 4) -> str:
        """Readable report: both equations, effects, Lenth limits, R^2 and (if any) ANOVA."""
        na = "n/a"

        def num(x: float | None, fmt: str = ".4g") -> str:
            return na if x is None or not math.isfinite(x) else format(x, fmt)

        lines = [
            f"Response {self.response}: {self.n_runs} runs, model {self.formula}, "
            f"residual df {self.residual_df}",
            "",
            "Coded equation (factors coded -1 ... +1):",
            "  " + self.equation("coded", sig=sig, unicode=unicode),
            "Actual equation (factors in the units of the run table):",
            "  " + self.equation("actual", sig=sig, unicode=unicode),
            "",
        ]
        lt = self.lenth
        if lt.pse is None:
            lines.append(f"Lenth: n/a (needs at least 3 effects, have {lt.n_effects})")
        else:
            lines.append(
                f"Lenth (full-model effects, m = {lt.n_effects}, d = {lt.df:.3g}, "
                f"alpha = {lt.alpha:g}): PSE = {lt.pse:.4g}, ME = {lt.me:.4g}, "
                f"SME = {lt.sme:.4g}"
            )
        if self.effects:
            header = (
                f"  {'term':<10}{'coef (coded)':>14}{'effect':>12}{'SS':>12}{'% contr':>9}"
                f"{'t Lenth':>9}{'p':>9}"
            )
            lines += ["Effects (effect = 2 x coded coefficient):", header]
            for e in self.effects:
                lines.append(
                    f"  {e.term:<10}{num(e.coded_coef):>14}{num(e.effect):>12}"
                    f"{num(e.sum_sq):>12}{num(e.pct_contribution, '.2f'):>9}"
                    f"{num(e.t_lenth, '.2f'):>9}{num(e.p_value, '.3g'):>9}"
                )
        r2 = "R²" if unicode else "R^2"
        why = " (no residual df)" if self.residual_df == 0 else ""
        lines += [
            "",
            f"{r2} = {num(self.r_squared)}   adjusted {r2} = {num(self.adj_r_squared)}{why}   "
            f"predicted {r2} = {num(self.pred_r_squared)}{why}",
        ]
        if self.anova is not None:
            lines += [
                "",
                "ANOVA (partial sums of squares):",
                f"  {'source':<12}{'SS':>12}{'df':>5}{'MS':>12}{'F':>10}{'p':>10}",
            ]
            for r in self.anova:
                lines.append(
                    f"  {r.source:<12}{num(r.sum_sq):>12}{r.df:>5}{num(r.mean_sq):>12}"
                    f"{num(r.f):>10}{num(r.p_value, '.3g'):>10}"
                )
        return "\n".join(lines)


def _fmt_coef(x: float, sig: int) -> str:
    if x == 0:
        return "0"
    ax = abs(x)
    if ax < 1e-4 or ax >= 1e7:
        return f"{x:.{max(sig - 1, 0)}e}"
    digits = max(0, sig - 1 - math.floor(math.log10(ax)))
    return f"{x:.{digits}f}"


def format_equation(
    response: str, coefs: Mapping[str, float], sig: int = 4, unicode: bool = True
) -> str:
    """``response = 22.25 + 1.581·A − 0.1966·B ...`` (``*`` and ``-`` when not unicode)."""
    minus, times = ("−", "·") if unicode else ("-", "*")
    b0 = float(coefs.get("Intercept", 0.0))
    text = _fmt_coef(b0, sig).replace("-", minus)
    for term, b in coefs.items():
        if term == "Intercept":
            continue
        b = float(b)
        sign = f" {minus} " if b < 0 else " + "
        name = term.replace(":", times)
        if unicode and is_square(term):
            name = name[: -len(SQUARE)] + "²"
        text += f"{sign}{_fmt_coef(abs(b), sig)}{times}{name}"
    return f"{response} = {text}"


# ----------------------------------------------------------------------------- fitting


def _check_factors(factors: Mapping[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    if not isinstance(factors, Mapping) or not factors:
        raise UserError("at least one factor (KEY=LOW:HIGH) is needed")
    out: dict[str, tuple[float, float]] = {}
    for key, levels in factors.items():
        if not isinstance(key, str) or not _IDENT.match(key) or keyword.iskeyword(key):
            raise UserError(
                f"factor name {key!r}: use a letter followed by letters, digits or '_' "
                "(it must also be the run-table column)"
            )
        if key in _RESERVED:
            raise UserError(f"factor name {key!r} is reserved; rename the column")
        try:
            low, high = (float(v) for v in levels)
        except (TypeError, ValueError):
            raise UserError(
                f"factor {key}: levels {levels!r} must be two numbers (low, high)"
            ) from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise UserError(f"factor {key}: levels {low:g}:{high:g} must be finite")
        if low == high:
            raise UserError(f"factor {key}: low == high == {low:g}; the two levels must differ")
        out[key] = (low, high)
    return out


def _numeric_column(runs: pd.DataFrame, column: str, what: str) -> np.ndarray:
    if column not in runs.columns:
        cols = ", ".join(str(c) for c in runs.columns)
        raise UserError(f"{what} column {column!r} is not in the run table (columns: {cols})")
    values = pd.to_numeric(runs[column], errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        rows = ", ".join(str(i + 1) for i in bad[:10]) + (" ..." if bad.size > 10 else "")
        raise UserError(
            f"{what} column {column!r} has missing, NaN or non-numeric values in data row(s) "
            f"{rows}; every run needs a finite number"
        )
    return values


def _first_aliased(exog: np.ndarray, names: Sequence[str]) -> str | None:
    rank = 0
    for j in range(exog.shape[1]):
        r = np.linalg.matrix_rank(exog[:, : j + 1])
        if r == rank:
            return names[j]
        rank = r
    return None


def _column(term: str) -> str:
    """The model-frame column (patsy name) of a term: ``A^2`` → ``A__sq``."""
    return f"{term[: -len(SQUARE)]}__sq" if is_square(term) else term


@dataclass
class _Ols:
    """An OLS fit with its coefficients and standard errors named by term (``A^2``)."""

    fit: Any
    params: pd.Series
    bse: pd.Series

    @property
    def model(self) -> Any:
        return self.fit.model

    @property
    def df_resid(self) -> float:
        return self.fit.df_resid

    @property
    def resid(self) -> Any:
        return self.fit.resid


def _ols(y: np.ndarray, values: Mapping[str, np.ndarray], terms: Sequence[str]) -> _Ols:
    """OLS of y on the terms (factor values given per key; squares computed here), with the
    parameters named by term (``A^2``, not the model frame's ``A__sq``)."""
    frame = pd.DataFrame(dict(values))
    for term in terms:
        if is_square(term):
            key = term[: -len(SQUARE)]
            frame[_column(term)] = np.asarray(values[key], dtype=float) ** 2
    frame[_Y] = y
    formula = f"{_Y} ~ {' + '.join(_column(t) for t in terms) if terms else '1'}"
    back = {_column(t): t for t in terms}
    with warnings.catch_warnings():  # rank and zero-df cases are checked and reported here
        warnings.simplefilter("ignore")
        res = smf.ols(formula, data=frame).fit()
        names = [back.get(n, n) for n in res.params.index]
        return _Ols(res, pd.Series(np.asarray(res.params), index=names),
                    pd.Series(np.asarray(res.bse), index=names))


def _coded_fit(
    y: np.ndarray, coded: dict[str, np.ndarray], terms: Sequence[str], response: str
) -> tuple[Any, np.ndarray]:
    res = _ols(y, coded, terms)
    exog = np.asarray(res.model.exog, dtype=float)
    names = list(res.params.index)
    n, p = exog.shape
    if n < p:
        raise UserError(
            f"response {response!r}: the run table has {n} runs but the model has {p} "
            f"coefficients (Intercept + {p - 1} terms); drop terms or add runs"
        )
    if np.linalg.matrix_rank(exog) < p:
        alias = _first_aliased(exog, names)
        raise UserError(
            f"response {response!r}: term {alias} cannot be estimated from these runs (it is "
            "aliased with earlier terms); drop it or add runs"
        )
    return res, exog


def _effects(
    res: Any, exog: np.ndarray, y: np.ndarray, terms: Sequence[str], pse: float | None
) -> list[Effect]:
    names = list(res.params.index)
    xtx_inv = np.linalg.inv(exog.T @ exog)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    df_resid = int(round(res.df_resid))
    out = []
    for term in terms:
        j = names.index(term)
        b = float(res.params.iloc[j])
        ss = b * b / float(xtx_inv[j, j])
        se = t = p = None
        if df_resid > 0:
            se = _finite(res.bse.iloc[j])
            if se is not None and se > 0:
                t = b / se
                p = float(2.0 * stats.t.sf(abs(t), df_resid))
        # A square's coefficient is its whole change from the centre to either edge: it has
        # no two-level effect (NaN, shown n/a).
        effect = math.nan if is_square(term) else 2.0 * b
        out.append(
            Effect(
                term=term,
                coded_coef=b,
                effect=effect,
                sum_sq=ss,
                pct_contribution=100.0 * ss / ss_tot if ss_tot > 0 else None,
                std_err=None if se is None else 2.0 * se,
                t=t,
                p_value=p,
                t_lenth=(effect / pse) if pse and not is_square(term) else None,
            )
        )
    return out


def _anova(
    effects: Sequence[Effect], y: np.ndarray, sse: float, df_resid: int, coded: pd.DataFrame
) -> list[AnovaRow]:
    n = y.size
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    mse = sse / df_resid

    def ftest(ss: float, df: int) -> tuple[float | None, float | None]:
        if mse <= 0 or df <= 0:
            return None, None
        f = (ss / df) / mse
        return f, float(stats.f.sf(f, df, df_resid))

    df_model = len(effects)
    ss_model = ss_tot - sse
    rows = [AnovaRow("Model", ss_model, df_model, ss_model / df_model if df_model else None,
                     *ftest(ss_model, df_model))]
    for e in effects:
        ss = float(e.sum_sq or 0.0)
        rows.append(AnovaRow(e.term, ss, 1, ss, *ftest(ss, 1)))
    rows.append(AnovaRow("Residual", sse, df_resid, mse, None, None))
    # lack of fit / pure error from runs repeated at identical factor settings
    groups = coded.round(9).groupby(list(coded.columns), sort=False).ngroup().to_numpy()
    pe_ss = 0.0
    for g in np.unique(groups):
        yg = y[groups == g]
        pe_ss += float(np.sum((yg - yg.mean()) ** 2))
    pe_df = n - int(np.unique(groups).size)
    lof_df = df_resid - pe_df
    if pe_df > 0 and lof_df > 0:
        lof_ss = max(sse - pe_ss, 0.0)
        pe_ms = pe_ss / pe_df
        f = p = None
        if pe_ms > 0:
            f = (lof_ss / lof_df) / pe_ms
            p = float(stats.f.sf(f, lof_df, pe_df))
        rows.append(AnovaRow("Lack of Fit", lof_ss, lof_df, lof_ss / lof_df, f, p))
        rows.append(AnovaRow("Pure Error", pe_ss, pe_df, pe_ms, None, None))
    rows.append(AnovaRow("Cor Total", ss_tot, n - 1, None, None, None))
    return rows


def fit_response(
    runs: pd.DataFrame,
    factors: Mapping[str, tuple[float, float]],
    response: str,
    terms: str | Sequence[str] | None = None,
    *,
    add_parents: bool = False,
    alpha: float = 0.05,
) -> FitResult:
    """Fit ``response`` on the factors (coded and actual) with a hierarchical term list.

    ``runs`` holds one column per factor key (actual values) and the response column;
    ``factors`` maps each key to its (low, high) levels, which define the coding. ``terms`` is a
    patsy right-hand side (default: the full model with all interactions). Lenth's PSE/ME/SME
    come from the effects of the full model when the runs can estimate it (else from the
    fitted model's effects).
    """
    if not isinstance(runs, pd.DataFrame):
        raise UserError("runs must be a pandas DataFrame")
    levels = _check_factors(factors)
    keys = list(levels)
    if not isinstance(response, str) or not response:
        raise UserError("the response column name must be a non-empty string")
    if response in levels:
        raise UserError(f"column {response!r} cannot be both a factor and the response")
    term_list = parse_terms(terms, keys, add_parents=add_parents)
    actual = {k: _numeric_column(runs, k, "factor") for k in keys}
    y = _numeric_column(runs, response, "response")
    coded = {
        k: (actual[k] - 0.5 * (lo + hi)) / (0.5 * (hi - lo)) for k, (lo, hi) in levels.items()
    }

    res_c, exog = _coded_fit(y, coded, term_list, response)
    n = int(y.size)
    df_resid = int(round(res_c.df_resid))

    # Lenth on the full-model effects (the half-normal plot's effects)
    all_terms = full_terms(keys)
    screen_res, screen_exog, screen_terms = res_c, exog, term_list
    if term_list != all_terms:
        try:
            screen_res, screen_exog = _coded_fit(y, coded, all_terms, response)
            screen_terms = all_terms
        except UserError:
            pass  # the runs cannot estimate the full model: screen the fitted terms
    raw = [2.0 * float(screen_res.params[t]) for t in screen_terms]
    lenth_result = lenth(raw, alpha=alpha)
    pse = lenth_result.pse
    screening = _effects(screen_res, screen_exog, y, screen_terms, pse)
    effects = (
        screening if screen_terms is term_list else _effects(res_c, exog, y, term_list, pse)
    )

    res_a = _ols(y, actual, term_list)
    names = ["Intercept", *term_list]
    coded_coefs = {t: float(res_c.params[t]) for t in names}
    actual_coefs = {t: float(res_a.params[t]) for t in names}

    ss_tot = float(np.sum((y - y.mean()) ** 2))
    sse = float(np.sum(np.asarray(res_c.resid, dtype=float) ** 2))
    r2 = adj = pred = None
    if ss_tot > 0:
        r2 = 1.0 - sse / ss_tot
        if df_resid > 0:
            adj = 1.0 - (sse / df_resid) / (ss_tot / (n - 1))
            hat = np.einsum("ij,jk,ik->i", exog, np.linalg.inv(exog.T @ exog), exog)
            if np.all(hat < 1.0 - 1e-9):
                press = float(np.sum((np.asarray(res_c.resid) / (1.0 - hat)) ** 2))
                pred = 1.0 - press / ss_tot
    anova = None
    if df_resid > 0:
        anova = _anova(effects, y, sse, df_resid, pd.DataFrame(coded))

    data = pd.DataFrame(actual)
    data[response] = y
    return FitResult(
        response=response,
        factors=levels,
        terms=term_list,
        coded=coded_coefs,
        actual=actual_coefs,
        r_squared=r2,
        adj_r_squared=adj,
        pred_r_squared=pred,
        residual_df=df_resid,
        n_runs=n,
        effects=effects,
        screening=screening,
        lenth=lenth_result,
        anova=anova,
        data=data,
    )


def reduced_terms(result: FitResult, criterion: str = "me") -> list[str]:
    """Terms whose |effect| exceeds Lenth's ME (or SME), plus the parents hierarchy needs."""
    if criterion not in ("me", "sme"):
        raise UserError(f"criterion {criterion!r}: allowed me, sme")
    limit = result.lenth.me if criterion == "me" else result.lenth.sme
    if limit is None:
        raise UserError(
            f"response {result.response!r}: Lenth's {criterion.upper()} is undefined "
            f"({result.lenth.n_effects} effects; at least 3 are needed), cannot reduce"
        )
    active = [e.term for e in result.screening if abs(e.effect) > limit]
    return hierarchical_closure(active, result.keys)


def fit_reduced(
    runs: pd.DataFrame,
    factors: Mapping[str, tuple[float, float]],
    response: str,
    criterion: str = "me",
    alpha: float = 0.05,
) -> FitResult:
    """Fit the full model, keep |effect| > ME (or SME) plus parents, refit that model."""
    full = fit_response(runs, factors, response, None, alpha=alpha)
    return fit_response(
        runs, factors, response, reduced_terms(full, criterion) or "1", alpha=alpha
    )
