"""Desirability and the optimiser on analytic surfaces (no simulation), and the optimize command
end to end on a small free-bag design (confirmation runs)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oopdrake.doe.analysis import fit_response
from oopdrake.doe.design import Factor, face_centered_ccd
from oopdrake.doe.goals import Goal, desirability, overall_desirability, parse_goals
from oopdrake.doe.optimize import optimize, prediction_interval
from oopdrake.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
FACTORS = [Factor("A", "airbag.mass_flow_scale", 1.4, 9.0),
           Factor("B", "airbag.strap_length_m", 0.14, 0.50),
           Factor("C", "airbag.fabric_permeability", 0.0, 0.01)]


def test_derringer_suich_desirabilities():
    g = Goal("y", "minimize", low=10.0, high=20.0)
    np.testing.assert_allclose(desirability(g, [5.0, 10.0, 15.0, 20.0, 25.0]),
                               [1.0, 1.0, 0.5, 0.0, 0.0])
    assert desirability(Goal("y", "minimize", 10.0, 20.0, weight=2.0), 15.0) == 0.25
    assert desirability(Goal("y", "maximize", 10.0, 20.0), 17.5) == 0.75
    np.testing.assert_array_equal(desirability(Goal("t", "in_range", 0.02, 0.035),
                                               [0.019, 0.02, 0.03, 0.036]), [0, 1, 1, 0])
    target = Goal("y", "target", 0.0, 4.0, target=1.0)
    np.testing.assert_allclose(desirability(target, [0.5, 1.0, 2.5]), [0.5, 1.0, 0.5])
    # D = (0.5^1 · 0.8^3)^(1/4); any zero makes D zero
    assert overall_desirability([(0.5, 1), (0.8, 3)]) == pytest.approx((0.5 * 0.8**3) ** 0.25)
    assert overall_desirability([(0.0, 3), (1.0, 3)]) == 0.0


def _runs(table: pd.DataFrame, **responses) -> pd.DataFrame:
    frames = []
    for config, values in responses.items():
        rows = table[["label", "std_order", "A", "B", "C"]].copy()
        rows.insert(0, "config", config)
        rows["status"] = "ok"
        for name, column in values.items():
            rows[name] = column
        frames.append(rows)
    return pd.concat(frames, ignore_index=True)


def test_minimax_optimum_of_two_configurations_with_a_range_constraint():
    """Two occupants with bowls centred at A = -0.5 and A = +0.5 (coded): the worst of the two
    is lowest half-way, at A = 0; a second response t = A must lie in [0.2, 1], which moves the
    optimum to the edge of that range, A = 0.2. B and C sit at their own minima."""
    table = face_centered_ccd(FACTORS)
    a, b, c = (table[f"{k}_coded"].to_numpy() for k in "ABC")
    bowl = {"kneel": (a + 0.5) ** 2 + (b - 0.4) ** 2 + 0.1 * c,
            "seated": (a - 0.5) ** 2 + (b - 0.4) ** 2 + 0.1 * c}
    runs = _runs(table, kneel={"y": bowl["kneel"], "t": a}, seated={"y": bowl["seated"], "t": a})
    best = optimize(runs, FACTORS, [Goal("y", "minimize", over="worst")], "face_centered_ccd")
    coded = {f.key: float(f.to_coded(best.levels[f.key])) for f in FACTORS}
    assert coded["A"] == pytest.approx(0.0, abs=2e-3)
    assert coded["B"] == pytest.approx(0.4, abs=2e-3)
    assert coded["C"] == pytest.approx(-1.0, abs=2e-3)
    goals = [Goal("y", "minimize", over="worst"),
             Goal("t", "in_range", low=0.2, high=1.0, over="each")]
    best = optimize(runs, FACTORS, goals, "face_centered_ccd")
    assert float(FACTORS[0].to_coded(best.levels["A"])) == pytest.approx(0.2, abs=2e-3)
    assert best.predicted["seated"]["y"] == pytest.approx((0.2 - 0.5) ** 2 - 0.1, abs=1e-4)
    assert all(p["d"] > 0 for p in best.desirabilities)


def test_a_goal_judges_only_its_configurations():
    """The occupant's bowl y (centred at A = -0.5) exists only with an occupant, the bag's
    deployment t = A only in the empty seat, where it must reach 0.2: each goal is fitted and
    judged only where it applies, and the optimum is the deployment limit, A = 0.2."""
    table = face_centered_ccd(FACTORS)
    a, b, c = (table[f"{k}_coded"].to_numpy() for k in "ABC")
    nan = np.full_like(a, np.nan)
    runs = _runs(table, occupied={"y": (a + 0.5) ** 2 + b**2 + c**2, "t": nan},
                 empty={"y": nan, "t": a})
    goals = [Goal("y", "minimize", configurations=("occupied",)),
             Goal("t", "maximize", low=0.1, high=0.2, configurations=("empty",))]
    best = optimize(runs, FACTORS, goals, "face_centered_ccd")
    assert float(FACTORS[0].to_coded(best.levels["A"])) == pytest.approx(0.2, abs=2e-3)
    assert set(best.predicted["occupied"]) == {"y"} and set(best.predicted["empty"]) == {"t"}
    assert best.predicted["occupied"]["y"] == pytest.approx(0.7**2, abs=1e-4)
    with pytest.raises(UserError, match="not in the batch"):
        optimize(runs, FACTORS, [Goal("y", "minimize", configurations=("rear",))],
                 "face_centered_ccd")


def test_a_log_transformed_goal_fits_an_exponential_surface_exactly():
    """y = exp(quadratic) over the CCD: its log is the quadratic, recovered exactly, so the
    optimum, its prediction and its interval (transformed back) are exact; the untransformed
    quadratic cannot fit it and misplaces the optimum's value."""
    table = face_centered_ccd(FACTORS)
    a, b, c = (table[f"{k}_coded"].to_numpy() for k in "ABC")

    def exponent(a, b, c):
        return 1.0 + 2.0 * (a - 0.3) ** 2 + 1.5 * (b + 0.2) ** 2 + 0.5 * c + 0.8 * a * b

    runs = _runs(table, occupied={"y": np.exp(exponent(a, b, c))})
    best = optimize(runs, FACTORS, [Goal("y", "minimize", transform="ln")], "face_centered_ccd")
    coded = np.array([float(f.to_coded(best.levels[f.key])) for f in FACTORS])
    from scipy.optimize import minimize

    exact = minimize(lambda x: exponent(*x), [0.0, 0.0, 0.0],
                     bounds=[(-1, 1)] * 3, method="L-BFGS-B", tol=1e-14).x
    np.testing.assert_allclose(coded, exact, atol=2e-3)
    y_star = float(np.exp(exponent(*coded)))
    assert best.predicted["occupied"]["y"] == pytest.approx(y_star, rel=1e-9)
    low, high = best.interval["occupied"]["y"]
    assert low == pytest.approx(y_star, rel=1e-6) and high == pytest.approx(y_star, rel=1e-6)
    plain = optimize(runs, FACTORS, [Goal("y", "minimize")], "face_centered_ccd")
    assert abs(plain.predicted["occupied"]["y"] / y_star - 1.0) > 0.05
    runs.loc[0, "y"] = 0.0
    with pytest.raises(UserError, match="transform ln needs values > 0"):
        optimize(runs, FACTORS, [Goal("y", "minimize", transform="ln")], "face_centered_ccd")


def test_prediction_interval_matches_the_textbook_formula():
    """PI = ŷ ± t(0.975, n − p) · s · √(1 + x'(X'X)⁻¹x) for a linear model on the CCD."""
    from scipy import stats

    table = face_centered_ccd(FACTORS)
    a, b, c = (table[f"{k}_coded"].to_numpy() for k in "ABC")
    table["y"] = 1.0 + 2.0 * a - b + 0.3 * np.sin(7.0 * np.arange(len(a)))  # a known wobble
    fit = fit_response(table, {f.key: (f.low, f.high) for f in FACTORS}, "y", "linear")
    x = np.column_stack([np.ones_like(a), a, b, c])
    beta, *_ = np.linalg.lstsq(x, table["y"].to_numpy(), rcond=None)
    resid = table["y"].to_numpy() - x @ beta
    dof = len(a) - 4
    s = np.sqrt(resid @ resid / dof)
    point = np.array([1.0, 0.5, -0.25, 0.0])  # A, B coded 0.5, -0.25; C at its centre
    half = stats.t.ppf(0.975, dof) * s * np.sqrt(1 + point @ np.linalg.inv(x.T @ x) @ point)
    levels = {"A": FACTORS[0].to_actual(0.5), "B": FACTORS[1].to_actual(-0.25)}
    low, high = prediction_interval(fit, levels)
    assert low == pytest.approx(point @ beta - half) and high == pytest.approx(point @ beta + half)


def test_goal_file_errors_name_the_entry(tmp_path):
    path = tmp_path / "d.yaml"
    assert parse_goals(path, None) == []
    for raw, needle in (([{"response": "y", "goal": "smallest"}], r"goals\[0\]\.goal"),
                        ([{"response": "y", "goal": "in_range", "low": 1}], "needs low and high"),
                        ([{"response": "y", "goal": "minimize", "weight": 0}], "weight"),
                        ([{"response": "y", "goal": "minimize", "over": "all"}], "over"),
                        ([{"response": "y", "goal": "minimize", "limit": 1}], "unknown key"),
                        ([{"response": "y", "goal": "minimize", "transform": "log10"}],
                         r"goals\[0\]\.transform"),
                        ([{"response": "y", "goal": "minimize", "configurations": "a"}],
                         r"goals\[0\]\.configurations"),
                        ({"response": "y"}, "expected a list")):
        with pytest.raises(UserError, match=needle):
            parse_goals(path, raw)


def test_optimize_command_confirms_the_optimum_by_simulation(tmp_path, capsys):
    """A two-factor CCD on the free bag (9 short runs): the optimum lies in the ranges, is
    simulated once in the configuration and written with predicted, interval and simulated
    values; a rerun reuses every run."""
    from oopdrake.cli import main

    design = tmp_path / "opt.yaml"
    design.write_text(
        "design: face_centered_ccd\n"
        "overrides: [duration_s=0.03]\n"
        "factors:\n"
        "  A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0}\n"
        "  C: {field: airbag.fabric_permeability, low: 0.0, high: 0.01}\n"
        f"configurations: [{ROOT / 'scenarios' / 'free_deployment.yaml'}]\n"
        "goals:\n"
        "  - {response: bag_peak_pressure_pa, goal: minimize}\n"
        "  - {response: bag_time_to_deployed_s, goal: in_range, low: 0.012, high: 0.025}\n")
    out = tmp_path / "out"
    assert main(["optimize", str(design), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    result = json.loads((out / "optimum.json").read_text())
    assert 1.4 <= result["factors"]["A"] <= 9.0 and 0.0 <= result["factors"]["C"] <= 0.01
    entry = result["configurations"]["free_deployment"]
    for response in ("bag_peak_pressure_pa", "bag_time_to_deployed_s"):
        low, high = entry["interval"][response]
        assert low <= entry["predicted"][response] <= high
        assert response in entry["simulated"]
    # the bag deployed in the asked window at the optimum, as predicted and as simulated
    assert 0.012 <= entry["predicted"]["bag_time_to_deployed_s"] <= 0.025
    assert (out / "optimum" / "free_deployment" / "summary.json").is_file()
    from oopdrake.doe.report import write_report

    write_report(out, responses=["bag_peak_pressure_pa"])
    md = (out / "report.md").read_text()
    section = md.split("## Optimised design point")[1]
    simulated = entry["simulated"]["bag_peak_pressure_pa"]
    assert f"{simulated:.4g}" in section and "prediction interval" in section
    capsys.readouterr()
    assert main(["optimize", str(design), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    assert "(9 reused, 0 run now)" in capsys.readouterr().out
    # a goal on a response the runs do not have: one line naming the file, the runs kept
    bad = tmp_path / "bad.yaml"
    bad.write_text(design.read_text().replace("bag_peak_pressure_pa", "peak_pressure"))
    assert main(["optimize", str(bad), "--out", str(out), "--workers", "2", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(bad) in err and "'peak_pressure'" in err
    assert "Traceback" not in err and len(list((out / "runs").rglob("summary.json"))) >= 9


def test_a_goal_on_an_unknown_configuration_is_refused_when_the_design_loads(tmp_path):
    from oopdrake.doe.design import load_design

    design = tmp_path / "d.yaml"
    design.write_text(
        "design: face_centered_ccd\n"
        "factors:\n"
        "  A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0}\n"
        f"configurations: [{ROOT / 'scenarios' / 'free_deployment.yaml'}]\n"
        "goals:\n"
        "  - {response: bag_peak_pressure_pa, goal: minimize, configurations: [empty]}\n")
    with pytest.raises(UserError, match=r"d\.yaml: goals\[0\]\.configurations: empty .*"
                                        "allowed: free_deployment"):
        load_design(design)
