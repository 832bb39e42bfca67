"""Tests for oopdrake.doe.analysis: the study's equations, Lenth's method, models, errors."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm

from oopdrake.doe.analysis import (
    fit_reduced,
    fit_response,
    format_equation,
    full_terms,
    hierarchical_closure,
    lenth,
    missing_parents,
    parse_terms,
    reduced_terms,
)
from oopdrake.doe.design import Factor, full_factorial
from oopdrake.errors import UserError

REFERENCE = Path(__file__).resolve().parents[1] / "reference"
RUNS_CSV = REFERENCE / "sid2s_doe_runs.csv"
EQUATIONS_CSV = REFERENCE / "sid2s_doe_equations.csv"
STUDY_LEVELS = {"A": (1.4, 9.0), "B": (14.0, 50.0), "C": (0.0, 0.01)}
TERMS_3 = ["A", "B", "C", "A:B", "A:C", "B:C", "A:B:C"]

# Montgomery, Design and Analysis of Experiments (8th ed., Wiley 2013), Example 6.2: the
# pilot-plant filtration-rate 2^4 (A temperature, B pressure, C formaldehyde concentration,
# D stirring rate), one replicate, responses in standard order, and its published effect
# estimates (Table 6.12). The text applies Lenth's method to these effects: PSE = 1.5 x 1.75 =
# 2.625 (s0 = 1.5 x 2.625 = 3.9375, trimming at 2.5 s0 = 9.84 leaves the ten smallest), ME =
# t(0.025, 5) PSE = 2.571 x 2.625 = 6.75 and SME = t(gamma, 5) PSE = 5.219 x 2.625 = 13.70,
# and the active effects are A, C, D, AC and AD, giving
# y = 70.06 + 10.81 x1 + 4.94 x3 + 7.31 x4 - 9.06 x1 x3 + 8.31 x1 x4.
FILTRATION_Y = [45, 71, 48, 65, 68, 60, 80, 65, 43, 100, 45, 104, 75, 86, 70, 96]
FILTRATION_EFFECTS = {
    "A": 21.625, "B": 3.125, "C": 9.875, "D": 14.625, "A:B": 0.125, "A:C": -18.125,
    "A:D": 16.625, "B:C": 2.375, "B:D": -0.375, "C:D": -1.125, "A:B:C": 1.875,
    "A:B:D": 4.125, "A:C:D": -1.625, "B:C:D": -2.625, "A:B:C:D": 1.375,
}
# Box, Hunter & Hunter, Statistics for Experimenters (2nd ed., 2005), pilot-plant 2^3 (T, C, K):
# yields in standard order and the published effects.
PILOT_Y = [60, 72, 54, 68, 52, 83, 45, 80]
PILOT_EFFECTS = {"A": 23.0, "B": -5.0, "C": 1.5, "A:B": 1.5, "A:C": 10.0, "B:C": 0.0,
                 "A:B:C": 0.5}


def _coded_runs(keys: str, y: list[float]) -> tuple[pd.DataFrame, dict]:
    factors = [Factor(k, f"x.{k}", -1.0, 1.0) for k in keys]
    table = full_factorial(factors)
    table["y"] = np.asarray(y, dtype=float)
    return table, {k: (-1.0, 1.0) for k in keys}


@pytest.fixture(scope="module")
def study_runs() -> pd.DataFrame:
    return pd.read_csv(RUNS_CSV)


# ----------------------------------------------------------------------------- acceptance


def _published() -> list[tuple[str, str, str]]:
    with EQUATIONS_CSV.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    out = []
    for row in rows:
        response = row.pop("response")
        if response == "lower_rib_mm":  # the source misprints this row: not testable
            continue
        out += [(response, term, text) for term, text in row.items()]
    return out


# The run table prints responses to 0.01, so the published (unrounded-data) coefficients can sit
# just beyond half a printed unit from a fit of the printed table. That happens for exactly
# these three of the 32 coefficients (0.51, 0.51 and 0.53 printed units); each is well inside
# the shift that rounding the eight responses to 0.01 can cause (0.005 * sum|row of X^-1|:
# 0.0146, 0.0122 and 0.468 here). They are held to 0.55 printed units; all others to 0.5.
ROUNDING_LIMITED = {
    ("upper_rib_mm", "A:B:C"),
    ("peak_rib_mm", "Intercept"),
    ("peak_rib_mm", "A:C"),
}


@pytest.mark.parametrize(("response", "term", "printed"), _published())
def test_saturated_actual_fit_reproduces_study_equation(
    study_runs: pd.DataFrame, response: str, term: str, printed: str
) -> None:
    result = _study_fit(study_runs, response)
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    unit = 10.0**-decimals
    value = result.actual[term]
    miss = abs(value - float(printed)) / unit
    if (response, term) in ROUNDING_LIMITED:
        assert miss <= 0.55, f"{response} {term}: fit {value:.6g} vs printed {printed}"
    else:
        assert round(value, decimals) == pytest.approx(float(printed), abs=1e-12)
        assert miss <= 0.5 + 1e-9, f"{response} {term}: fit {value:.6g} vs printed {printed}"


_FITS: dict[str, object] = {}


def _study_fit(runs: pd.DataFrame, response: str):
    if response not in _FITS:
        _FITS[response] = fit_response(runs, STUDY_LEVELS, response, None)
    return _FITS[response]


def test_saturated_fit_is_exact_and_has_no_undefined_numbers(study_runs: pd.DataFrame) -> None:
    result = _study_fit(study_runs, "peak_rib_mm")
    assert result.terms == TERMS_3
    assert list(result.actual) == ["Intercept", *TERMS_3]
    assert result.residual_df == 0
    assert result.r_squared == pytest.approx(1.0)
    assert result.adj_r_squared is None and result.pred_r_squared is None
    assert result.anova is None
    levels = {k: study_runs[k].to_numpy() for k in "ABC"}
    np.testing.assert_allclose(result.predict(levels), study_runs["peak_rib_mm"], atol=1e-9)
    # the actual-units polynomial evaluated by hand gives the same predictions
    a, b, c = (study_runs[k].to_numpy() for k in "ABC")
    co = result.actual
    by_hand = (co["Intercept"] + co["A"] * a + co["B"] * b + co["C"] * c + co["A:B"] * a * b
               + co["A:C"] * a * c + co["B:C"] * b * c + co["A:B:C"] * a * b * c)
    np.testing.assert_allclose(by_hand, study_runs["peak_rib_mm"], atol=1e-8)
    # effects are the classical contrasts: mean at high minus mean at low
    y = study_runs["peak_rib_mm"].to_numpy()
    coded_a = np.where(a > 5.2, 1.0, -1.0)
    effect_a = y[coded_a > 0].mean() - y[coded_a < 0].mean()
    eff = {e.term: e for e in result.effects}
    assert eff["A"].effect == pytest.approx(effect_a)
    assert eff["A"].effect == pytest.approx(2 * result.coded["A"])
    assert sum(e.pct_contribution for e in result.effects) == pytest.approx(100.0)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    assert eff["A"].sum_sq == pytest.approx(8 * result.coded["A"] ** 2)
    assert eff["A"].pct_contribution == pytest.approx(100 * eff["A"].sum_sq / ss_tot)
    assert all(e.p_value is None and e.std_err is None for e in result.effects)
    payload = result.to_dict()
    text = json.dumps(payload, allow_nan=False)
    assert "NaN" not in text
    assert payload["adj_r_squared"] is None and payload["pred_r_squared"] is None
    assert set(payload) >= {"response", "terms", "coded", "actual", "r_squared",
                            "adj_r_squared", "pred_r_squared", "residual_df", "effects",
                            "lenth"}
    assert set(payload["lenth"]) >= {"pse", "me", "sme"}
    summary = result.summary()
    assert "nan" not in summary.lower() and "n/a" in summary


# ----------------------------------------------------------------------------- Lenth


def test_lenth_on_montgomery_filtration_example() -> None:
    runs, levels = _coded_runs("ABCD", FILTRATION_Y)
    result = fit_response(runs, levels, "y")
    effects = {e.term: e.effect for e in result.effects}
    assert list(effects) == list(FILTRATION_EFFECTS)
    for term, published in FILTRATION_EFFECTS.items():
        assert effects[term] == pytest.approx(published, abs=1e-9), term
    lt = result.lenth
    assert lt.n_effects == 15 and lt.df == pytest.approx(5.0)
    assert lt.pse == pytest.approx(2.625)
    assert lt.me == pytest.approx(6.75, abs=0.005)
    assert lt.sme == pytest.approx(13.70, abs=0.005)
    assert lt.t_crit == pytest.approx(2.571, abs=5e-4)
    assert lt.t_simultaneous == pytest.approx(5.219, abs=5e-4)
    # the same numbers straight from the effects
    direct = lenth(list(FILTRATION_EFFECTS.values()))
    assert (direct.pse, direct.me, direct.sme) == pytest.approx((lt.pse, lt.me, lt.sme))


def test_reduced_model_on_montgomery_example() -> None:
    runs, levels = _coded_runs("ABCD", FILTRATION_Y)
    full = fit_response(runs, levels, "y")
    assert reduced_terms(full, "me") == ["A", "C", "D", "A:C", "A:D"]
    # C (|effect| 9.875) is below the SME (13.70) but comes back as a parent of A:C
    assert [e.term for e in full.screening if abs(e.effect) > full.lenth.sme] == [
        "A", "D", "A:C", "A:D"]
    assert reduced_terms(full, "sme") == ["A", "C", "D", "A:C", "A:D"]
    reduced = fit_reduced(runs, levels, "y")
    assert reduced.terms == ["A", "C", "D", "A:C", "A:D"]
    published = {"Intercept": 70.06, "A": 10.81, "C": 4.94, "D": 7.31, "A:C": -9.06,
                 "A:D": 8.31}
    for term, value in published.items():
        assert round(reduced.coded[term], 2) == pytest.approx(value), term
    # R^2, adjusted and predicted R^2 from first principles
    y = np.asarray(FILTRATION_Y, dtype=float)
    x = {k: runs[k].to_numpy() for k in "ABCD"}
    design = np.column_stack([np.ones(16), x["A"], x["C"], x["D"], x["A"] * x["C"],
                              x["A"] * x["D"]])
    beta, *_ = np.linalg.lstsq(design, y, rcond=None)
    resid = y - design @ beta
    hat = np.diag(design @ np.linalg.inv(design.T @ design) @ design.T)
    sse, sst = float(resid @ resid), float(np.sum((y - y.mean()) ** 2))
    assert reduced.residual_df == 10
    assert reduced.r_squared == pytest.approx(1 - sse / sst)
    assert reduced.adj_r_squared == pytest.approx(1 - (sse / 10) / (sst / 15))
    assert reduced.pred_r_squared == pytest.approx(
        1 - float(np.sum((resid / (1 - hat)) ** 2)) / sst)
    assert reduced.r_squared == pytest.approx(0.966, abs=5e-4)
    # ANOVA agrees with statsmodels' own table for this orthogonal design
    frame = runs[list("ABCD")].assign(y=y)
    table = anova_lm(smf.ols("y ~ A + C + D + A:C + A:D", data=frame).fit(), typ=3)
    rows = {r.source: r for r in reduced.anova}
    for term in reduced.terms:
        assert rows[term].sum_sq == pytest.approx(table.loc[term, "sum_sq"])
        assert rows[term].f == pytest.approx(table.loc[term, "F"])
        assert rows[term].p_value == pytest.approx(table.loc[term, "PR(>F)"])
    assert rows["Residual"].df == 10 and rows["Cor Total"].df == 15
    assert rows["Model"].sum_sq == pytest.approx(sst - sse)
    effects = {e.term: e for e in reduced.effects}
    assert effects["A"].p_value is not None and effects["A"].p_value < 1e-4
    json.dumps(reduced.to_dict(), allow_nan=False)


def test_lenth_on_box_hunter_hunter_pilot_plant() -> None:
    runs, levels = _coded_runs("ABC", PILOT_Y)
    result = fit_response(runs, levels, "y")
    for e in result.effects:
        assert e.effect == pytest.approx(PILOT_EFFECTS[e.term], abs=1e-9), e.term
    # |effects| 0, .5, 1.5, 1.5, 5, 10, 23: s0 = 1.5 x 1.5 = 2.25, trim at 5.625 keeps five,
    # PSE = 1.5 x median(0, .5, 1.5, 1.5, 5) = 2.25; d = 7/3
    lt = result.lenth
    assert lt.pse == pytest.approx(2.25)
    assert lt.df == pytest.approx(7 / 3)
    from scipy import stats

    assert lt.me == pytest.approx(stats.t.ppf(0.975, 7 / 3) * 2.25)
    gamma = 0.5 * (1 + 0.95 ** (1 / 7))
    assert lt.sme == pytest.approx(stats.t.ppf(gamma, 7 / 3) * 2.25)
    assert lt.t_bonferroni == pytest.approx(stats.t.ppf(1 - 0.05 / 14, 7 / 3))
    assert {e.term: e.t_lenth for e in result.effects}["A"] == pytest.approx(23 / 2.25)


def test_lenth_degenerate_cases() -> None:
    none = lenth([1.0, 2.0])
    assert (none.pse, none.me, none.sme, none.df) == (None, None, None, None)
    assert none.to_dict()["pse"] is None
    zero = lenth([0.0, 0.0, 0.0, 5.0])
    assert zero.pse == 0.0 and zero.me == 0.0
    with pytest.raises(UserError, match="alpha"):
        lenth([1, 2, 3], alpha=1.5)
    runs, levels = _coded_runs("AB", [1.0, 1.0, 1.0, 1.0])  # constant response
    result = fit_response(runs, levels, "y")
    assert result.r_squared is None  # no variation to explain
    assert all(e.t_lenth is None and e.pct_contribution is None for e in result.effects)
    json.dumps(result.to_dict(), allow_nan=False)


# ----------------------------------------------------------------------------- terms


def test_full_terms_and_parsing() -> None:
    assert full_terms("ABC") == TERMS_3
    assert parse_terms(None, "ABC") == TERMS_3
    assert parse_terms("A*B*C", "ABC") == TERMS_3
    assert parse_terms("A+B+C+A:B+A:C", "ABC") == ["A", "B", "C", "A:B", "A:C"]
    assert parse_terms("B:A + C + A + B", "ABC") == ["A", "B", "C", "A:B"]
    assert parse_terms("A*B + C", list("ABC")) == ["A", "B", "C", "A:B"]
    assert parse_terms(["A", "B", "A:B"], "AB") == ["A", "B", "A:B"]
    assert parse_terms("A+B+AB", "AB") == ["A", "B", "A:B"]  # Design-Expert shorthand
    assert parse_terms("1", "AB") == []
    assert parse_terms("A:C", "ABC", add_parents=True) == ["A", "C", "A:C"]
    assert missing_parents(["A", "A:B", "A:B:C"]) == {"A:B": ["B"],
                                                      "A:B:C": ["B", "C", "A:C", "B:C"]}
    assert hierarchical_closure(["B:C", "A"], "ABC") == ["A", "B", "C", "B:C"]


@pytest.mark.parametrize(
    ("terms", "match"),
    [
        ("A+A:B", "not hierarchical .*A:B needs B"),
        ("A+B+C+A:B:C", "not hierarchical"),
        ("A+D", "'D' is not a factor"),
        ("A+I(A**2)", "is not a factor"),
        ("A+B-1", "intercept cannot be removed"),
        ("y ~ A", "right-hand side"),
        ("A+*B", "cannot parse"),
    ],
)
def test_bad_terms(terms: str, match: str) -> None:
    with pytest.raises(UserError, match=match):
        parse_terms(terms, "ABC")


def test_hierarchical_reduced_model_coded_and_actual_agree(study_runs: pd.DataFrame) -> None:
    result = fit_response(study_runs, STUDY_LEVELS, "upper_rib_mm", "A+C+A:C")
    assert result.terms == ["A", "C", "A:C"] and result.residual_df == 4
    assert list(result.actual) == ["Intercept", "A", "C", "A:C"]
    rng = np.random.default_rng(0)
    a, c = rng.uniform(1.4, 9.0, 20), rng.uniform(0.0, 0.01, 20)
    co = result.actual
    actual_pred = co["Intercept"] + co["A"] * a + co["C"] * c + co["A:C"] * a * c
    np.testing.assert_allclose(result.predict({"A": a, "C": c}), actual_pred, rtol=1e-10)
    assert result.anova is not None and result.adj_r_squared is not None
    # the reduced coded coefficients equal the saturated ones (orthogonal design)
    full = _study_fit(study_runs, "upper_rib_mm")
    for term in ["Intercept", "A", "C", "A:C"]:
        assert result.coded[term] == pytest.approx(full.coded[term])
    # Lenth limits always come from the full-model effects
    assert result.lenth.pse == pytest.approx(full.lenth.pse)
    with pytest.raises(UserError, match="not hierarchical"):
        fit_response(study_runs, STUDY_LEVELS, "upper_rib_mm", "A+A:C")
    grown = fit_response(study_runs, STUDY_LEVELS, "upper_rib_mm", "A:C", add_parents=True)
    assert grown.terms == ["A", "C", "A:C"]


def test_center_points_give_pure_error_and_lack_of_fit() -> None:
    factors = [Factor("A", "x.a", 10.0, 20.0), Factor("B", "x.b", 0.0, 1.0)]
    runs = full_factorial(factors, center_points=3)
    runs["y"] = [10.0, 14.0, 11.0, 17.0, 15.0, 15.4, 14.8]
    result = fit_response(runs, {"A": (10, 20), "B": (0, 1)}, "y")
    assert result.residual_df == 3
    rows = {r.source: r for r in result.anova}
    assert rows["Pure Error"].df == 2 and rows["Lack of Fit"].df == 1
    centre = np.array([15.0, 15.4, 14.8])
    assert rows["Pure Error"].sum_sq == pytest.approx(float(np.sum((centre - centre.mean()) ** 2)))
    assert rows["Lack of Fit"].sum_sq + rows["Pure Error"].sum_sq == pytest.approx(
        rows["Residual"].sum_sq)
    assert result.pred_r_squared is not None
    json.dumps(result.to_dict(), allow_nan=False)


def test_format_equation() -> None:
    coefs = {"Intercept": 22.2549, "A": 1.58099, "B": -0.196594, "A:B": -0.0304094,
             "C": -2279.73}
    assert format_equation("peak_rib_mm", coefs) == (
        "peak_rib_mm = 22.25 + 1.581·A − 0.1966·B − 0.03041·A·B − 2280·C"
    )
    assert format_equation("y", {"Intercept": -1.5, "A": 2e-6}, unicode=False) == (
        "y = -1.500 + 2.000e-06*A"
    )


# ----------------------------------------------------------------------------- errors


def test_input_errors_name_the_column() -> None:
    runs, levels = _coded_runs("ABC", PILOT_Y)
    with pytest.raises(UserError, match="response column 'yield'.*columns: std_order"):
        fit_response(runs, levels, "yield")
    with pytest.raises(UserError, match="factor column 'D'"):
        fit_response(runs, {**levels, "D": (0, 1)}, "y")
    bad = runs.copy()
    bad.loc[2, "y"] = math.nan
    with pytest.raises(UserError, match=r"response column 'y' .*NaN.* row\(s\) 3"):
        fit_response(bad, levels, "y")
    text = runs.copy()
    text["y"] = text["y"].astype(object)
    text.loc[0, "y"] = "crashed"
    with pytest.raises(UserError, match="response column 'y'.*row\\(s\\) 1"):
        fit_response(text, levels, "y")
    missing_level = runs.copy()
    missing_level.loc[5, "B"] = math.nan
    with pytest.raises(UserError, match="factor column 'B'.*row\\(s\\) 6"):
        fit_response(missing_level, levels, "y")
    with pytest.raises(UserError, match="low == high"):
        fit_response(runs, {**levels, "C": (1.0, 1.0)}, "y")
    with pytest.raises(UserError, match="both a factor and the response"):
        fit_response(runs, levels, "A")
    with pytest.raises(UserError, match="factor name"):
        fit_response(runs, {"A B": (0, 1)}, "y")


def test_too_few_runs_and_aliased_terms() -> None:
    runs, levels = _coded_runs("ABC", PILOT_Y)
    half = runs.iloc[:4]  # C is always low here
    with pytest.raises(UserError, match="'y'.*4 runs but the model has 8 coefficients"):
        fit_response(half, levels, "y")
    with pytest.raises(UserError, match="term C cannot be estimated"):
        fit_response(half, levels, "y", "A+B+C")
    small = fit_response(half, levels, "y", "A+B")  # full model not estimable: screen A, B
    assert small.lenth.pse is None and small.residual_df == 1
    with pytest.raises(UserError, match="Lenth's ME is undefined"):
        reduced_terms(small)
