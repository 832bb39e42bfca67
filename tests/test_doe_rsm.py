"""Response-surface designs and quadratic models: known answers (no simulation)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oopdrake.cli import main
from oopdrake.doe.analysis import fit_response, parse_terms
from oopdrake.doe.batch import load_batch_design, plan_runs
from oopdrake.doe.design import (
    Factor,
    box_behnken,
    face_centered_ccd,
    full_factorial,
    load_design,
    space_filling,
)
from oopdrake.doe.rsm import fit_summary, format_fit_summary
from oopdrake.errors import UserError

ROOT = Path(__file__).resolve().parents[1]
FACTORS = [Factor("A", "airbag.mass_flow_scale", 1.4, 9.0),
           Factor("B", "airbag.strap_length_m", 0.14, 0.50),
           Factor("C", "airbag.fabric_permeability", 0.0, 0.01)]
LEVELS = {f.key: (f.low, f.high) for f in FACTORS}
#: Coded coefficients of a known quadratic surface.
TRUE = {"Intercept": 3.0, "A": 1.5, "B": -0.7, "C": 0.2, "A:B": 0.4, "A:C": 0.25, "B:C": -0.3,
        "A^2": 1.1, "B^2": -0.6, "C^2": 0.05}


def _coded(table: pd.DataFrame) -> dict[str, np.ndarray]:
    return {f.key: table[f"{f.key}_coded"].to_numpy() for f in FACTORS}


def _surface(x: dict[str, np.ndarray]) -> np.ndarray:
    y = TRUE["Intercept"] + 0.0 * x["A"]
    for term, b in TRUE.items():
        if term == "Intercept":
            continue
        parts = [term[:-2]] * 2 if term.endswith("^2") else term.split(":")
        y = y + b * np.prod([x[p] for p in parts], axis=0)
    return y


def test_face_centred_ccd_is_the_cube_plus_axial_and_centre_points():
    ccd, cube = face_centered_ccd(FACTORS), full_factorial(FACTORS)
    assert len(ccd) == 8 + 6 + 1
    # the cube is the 2^k itself: the same labels and levels, so a 2^k batch is reused
    pd.testing.assert_frame_equal(ccd.iloc[:8].reset_index(drop=True), cube)
    axial = ccd[ccd.point_type == "axial"]
    coded = axial[[f"{k}_coded" for k in "ABC"]].to_numpy()
    assert (np.count_nonzero(coded, axis=1) == 1).all() and set(np.abs(coded).sum(1)) == {1.0}
    assert sorted(axial.label) == sorted(f"axial_{k}{s}" for k in "ABC" for s in "-+")
    assert ccd.iloc[-1].label == "center" and (ccd.iloc[-1][["A_coded", "B_coded",
                                                             "C_coded"]] == 0).all()
    for f in FACTORS:  # face centred: nothing leaves the ranges
        assert ccd[f.key].between(f.low, f.high).all()


def test_box_behnken_takes_edge_midpoints_and_needs_three_factors():
    bbd = box_behnken(FACTORS)
    edges = bbd[bbd.point_type == "edge"][[f"{k}_coded" for k in "ABC"]].to_numpy()
    assert len(edges) == 12 and len(bbd) == 13
    assert ((edges == 0).sum(axis=1) == 1).all() and (np.abs(edges).sum(axis=1) == 2).all()
    assert len({tuple(p) for p in edges}) == 12
    with pytest.raises(UserError, match="at least 3 factors"):
        box_behnken(FACTORS[:2])
    with pytest.raises(UserError, match="at least 2 factors"):
        face_centered_ccd(FACTORS[:1])


@pytest.mark.parametrize("kind", ["latin_hypercube", "sobol"])
def test_space_filling_points_are_seeded_and_inside_the_ranges(kind):
    a = space_filling(FACTORS, kind, 16, seed=7)
    b = space_filling(FACTORS, kind, 16, seed=7)
    pd.testing.assert_frame_equal(a, b)
    assert not a.equals(space_filling(FACTORS, kind, 16, seed=8))
    for f in FACTORS:
        assert a[f.key].between(f.low, f.high).all()
        coded = a[f"{f.key}_coded"].to_numpy()
        if kind == "latin_hypercube":  # one point in each of the 16 strata of every factor
            strata = np.floor((coded + 1.0) / 2.0 * 16).astype(int)
            assert sorted(strata) == list(range(16))
    with pytest.raises(UserError, match="points"):
        space_filling(FACTORS, kind, 3)


def test_quadratic_of_known_coefficients_is_recovered_exactly_on_a_ccd():
    table = face_centered_ccd(FACTORS)
    table["y"] = _surface(_coded(table))
    fit = fit_response(table, LEVELS, "y", "quadratic")
    assert fit.terms == ["A", "B", "C", "A:B", "A:C", "B:C", "A^2", "B^2", "C^2"]
    for term, b in TRUE.items():
        assert fit.coded[term] == pytest.approx(b, abs=1e-10), term
    # the actual-units equation is the same surface: compare at points off the design
    rng = np.random.default_rng(3)
    points = {f.key: rng.uniform(f.low, f.high, 20) for f in FACTORS}
    coded = {f.key: np.asarray(f.to_coded(points[f.key])) for f in FACTORS}
    actual = fit.actual["Intercept"] + sum(
        b * np.prod([points[p] for p in ([t[:-2]] * 2 if t.endswith("^2") else t.split(":"))],
                    axis=0)
        for t, b in fit.actual.items() if t != "Intercept")
    np.testing.assert_allclose(actual, _surface(coded), rtol=1e-9)
    np.testing.assert_allclose(fit.predict(points), _surface(coded), rtol=1e-9)
    assert "A²" in fit.equation("coded") and "A^2" in fit.equation("coded", unicode=False)
    assert fit.pred_r_squared == pytest.approx(1.0)


def test_a_two_level_design_cannot_estimate_squares():
    """On ±1 levels A² is 1 at every run: the same column as the intercept."""
    table = full_factorial(FACTORS)
    table["y"] = _surface(_coded(table))
    with pytest.raises(UserError, match="A\\^2 cannot be estimated.*aliased"):
        fit_response(table, LEVELS, "y", "A + B + A^2")
    rows = fit_summary(table, LEVELS, "y")
    assert [r.estimable for r in rows] == [True, True, False]


def test_square_terms_parse_and_keep_hierarchy():
    keys = list("ABC")
    assert parse_terms("A + B + A:B + A^2", keys) == ["A", "B", "A:B", "A^2"]
    assert parse_terms("quadratic", keys) == ["A", "B", "C", "A:B", "A:C", "B:C",
                                              "A^2", "B^2", "C^2"]
    assert parse_terms("linear", keys) == keys
    assert parse_terms("B^2", keys, add_parents=True) == ["B", "B^2"]
    with pytest.raises(UserError, match="B\\^2 needs B"):
        parse_terms("A + B^2", keys)
    with pytest.raises(UserError, match="not a factor"):
        parse_terms("A + D^2", keys)


def test_fit_summary_sequential_f_by_hand_and_the_suggested_model():
    table = face_centered_ccd(FACTORS)
    x = _coded(table)
    # the known quadratic plus a small cubic A·B·C, which no order here can fit
    table["y"] = _surface(x) + 0.01 * x["A"] * x["B"] * x["C"]
    rows = fit_summary(table, LEVELS, "y")
    assert [r.order for r in rows] == ["linear", "2fi", "quadratic"]
    by = {r.order: r for r in rows}
    assert by["quadratic"].suggested and not by["linear"].suggested
    # sequential F of the squares by hand: extra SS of 2FI -> quadratic over the quadratic MSE
    fits = {o: fit_response(table, LEVELS, "y", o) for o in ("2fi", "quadratic")}
    sse = {o: float(np.sum((table["y"] - f.predict({k: table[k] for k in "ABC"})) ** 2))
           for o, f in fits.items()}
    assert sse["quadratic"] == pytest.approx(8 * 0.01**2)  # the cubic is orthogonal to it
    f_hand = ((sse["2fi"] - sse["quadratic"]) / 3) / (sse["quadratic"] / (15 - 10))
    assert by["quadratic"].sequential_f == pytest.approx(f_hand)
    assert by["quadratic"].sequential_p < 1e-6
    assert by["quadratic"].press < by["2fi"].press < by["linear"].press
    text = format_fit_summary("y", rows)
    assert "suggested" in text and "no pure error" in text


def test_a_linear_response_suggests_the_linear_model():
    """Every order fits a plane exactly (PRESS 0 for all): the simplest one is suggested."""
    table = face_centered_ccd(FACTORS)
    x = _coded(table)
    table["y"] = 1.0 + 2.0 * x["A"] - x["C"]
    rows = fit_summary(table, LEVELS, "y")
    assert [r.suggested for r in rows] == [True, False, False]


def _design(tmp_path: Path, design: str, extra: str = "") -> Path:
    path = tmp_path / f"{design}.yaml"
    path.write_text(
        f"design: {design}\n{extra}factors:\n"
        "  A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0}\n"
        "  B: {field: airbag.strap_length_m, low: 0.14, high: 0.50}\n"
        "  C: {field: airbag.fabric_permeability, low: 0.0, high: 0.01}\n"
        f"configurations: [{ROOT / 'scenarios' / 'free_deployment.yaml'}]\n")
    return path


def test_a_ccd_batch_reuses_the_folders_of_the_factorial_batch(tmp_path):
    """Augmenting a finished 2^k: its corner runs have the same folders and the same scenario
    overrides in the CCD, so resume reuses them; only the axial and centre points are new."""
    out = tmp_path / "out"
    cube = {s.folder: s.overrides for s in plan_runs(
        load_batch_design(_design(tmp_path, "full_factorial")), out)}
    ccd = {s.folder: s.overrides for s in plan_runs(
        load_batch_design(_design(tmp_path, "face_centered_ccd")), out)}
    assert len(cube) == 8 and len(ccd) == 15
    assert {f: ccd[f] for f in cube} == cube
    new = sorted(f.name for f in ccd if f not in cube)
    assert new == sorted(["center_1", *(f"axial_{k}{s}" for k in "ABC" for s in "-+")])


def test_design_files_of_the_new_types(tmp_path):
    assert load_design(_design(tmp_path, "box_behnken")).n_runs == 13
    assert load_design(_design(tmp_path, "face_centered_ccd", "center_points: 0\n")).n_runs == 14
    assert load_design(_design(tmp_path, "sobol", "points: 8\nseed: 2\n")).n_runs == 8
    with pytest.raises(UserError, match="points is missing"):
        load_design(_design(tmp_path, "latin_hypercube"))
    with pytest.raises(UserError, match="points applies only"):
        load_design(_design(tmp_path, "box_behnken", "points: 8\n"))


def test_fit_cli_quadratic_json_names_squares_and_prints_the_fit_summary(tmp_path, capsys):
    table = face_centered_ccd(FACTORS)
    table["y"] = _surface(_coded(table))
    csv = tmp_path / "runs.csv"
    table.to_csv(csv, index=False)
    factors = [a for f in FACTORS for a in ("--factor", f"{f.key}={f.low}:{f.high}")]
    assert main(["fit", str(csv), *factors, "--response", "y", "--terms", "quadratic",
                 "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["coded"]["A^2"] == pytest.approx(1.1)
    assert {"Intercept", "A", "A:B", "A^2"} <= set(payload["actual"])
    assert main(["fit", str(csv), *factors, "--response", "y", "--fit-summary"]) == 0
    assert "suggested" in capsys.readouterr().out
    table["y"] = _wobbled(table, {"Intercept": 1.0, "A": 2.0, "A^2": 1.0})
    table.to_csv(csv, index=False)
    assert main(["fit", str(csv), *factors, "--response", "y", "--reduce", "backward",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["terms"] == ["A", "A^2"]


def test_report_of_a_ccd_batch_shows_the_fit_summary_and_the_quadratic(tmp_path):
    """A synthetic CCD batch folder (runs.csv + design.json) with a known quadratic response:
    the report suggests the quadratic model and prints its equation with the squares."""
    from oopdrake.doe.report import write_report

    out = tmp_path / "batch"
    out.mkdir()
    table = face_centered_ccd(FACTORS)
    labels = [("center_1" if lab == "center" else lab) for lab in table["label"]]
    runs = pd.DataFrame({"config": "kneel", "label": labels, "std_order": table["std_order"],
                         "run_order": table["std_order"], "A": table["A"], "B": table["B"],
                         "C": table["C"], "status": "ok", "reason": "",
                         "folder": [f"runs/kneel/{x}" for x in labels]})
    runs["peak_rib_deflection_mm"] = _surface(_coded(table))
    runs.to_csv(out / "runs.csv", index=False)
    meta = {"design_file": "rsm.yaml", "design": "face_centered_ccd", "center_points": 1,
            "factors": [{"key": f.key, "field": f.field, "low": f.low, "high": f.high,
                         "name": f.name, "unit": f.unit} for f in FACTORS]}
    (out / "design.json").write_text(json.dumps(meta))
    write_report(out)
    md = (out / "report.md").read_text()
    assert "face-centred central composite design" in md and "full factorial" not in md
    assert "Fit summary" in md and "suggested" in md
    section = md.split("Response peak_rib_deflection_mm")[1]
    assert "A^2 + B^2 + C^2" in section  # the fitted model is the quadratic
    assert "1.100·A²" in section  # the known coded coefficient of A²
    assert "Sobol' first-order index" in section
    assert (out / "figures" / "kneel" / "peak_rib_deflection_mm_sobol.png").is_file()
    assert (out / "figures" / "kneel" / "peak_rib_deflection_mm_residuals.png").is_file()


def test_the_study_rsm_design_reuses_every_run_of_the_main_job(tmp_path):
    """scenarios/rsm_doe.yaml augments scenarios/paper_doe.yaml: all 24 runs of the main job
    are among its runs with the same overrides; 7 new points per TWG configuration, and the 15
    points of the face-centred CCD in the empty seat, where the deployment goal is judged."""
    paper = {s.folder: s.overrides for s in plan_runs(
        load_batch_design(ROOT / "scenarios" / "paper_doe.yaml"), tmp_path)}
    rsm = {s.folder: s.overrides for s in plan_runs(
        load_batch_design(ROOT / "scenarios" / "rsm_doe.yaml"), tmp_path)}
    assert len(paper) == 24 and len(rsm) == 4 * 15
    assert {f: rsm[f] for f in paper} == paper
    empty = [f for f in rsm if f.parent.name == "vehicle_empty_seat"]
    assert len(empty) == 15


def test_sobol_indices_of_the_ishigami_function():
    """Ishigami (a = 7, b = 0.1) on [-π, π]³: S1 = 0.3139, 0.4424, 0 and ST = 0.5576, 0.4424,
    0.2437 (Saltelli et al. 2008, Global Sensitivity Analysis, §4.6)."""
    from oopdrake.doe.sensitivity import sobol_indices

    def ishigami(x):
        return (np.sin(x["x1"]) + 7.0 * np.sin(x["x2"]) ** 2
                + 0.1 * x["x3"] ** 4 * np.sin(x["x1"]))

    bounds = {k: (-np.pi, np.pi) for k in ("x1", "x2", "x3")}
    got = {i.factor: i for i in sobol_indices(ishigami, bounds, base_samples=2**13)}
    for key, s1, st in (("x1", 0.3139, 0.5576), ("x2", 0.4424, 0.4424), ("x3", 0.0, 0.2437)):
        assert got[key].first_order == pytest.approx(s1, abs=0.03), key
        assert got[key].total == pytest.approx(st, abs=0.03), key
    again = sobol_indices(ishigami, bounds, base_samples=2**13)
    assert [i.total for i in again] == [got[k].total for k in ("x1", "x2", "x3")]


def test_sobol_indices_of_a_fitted_additive_surface():
    """y = 2·A + B (coded, uniform on ±1): variances 4/3 and 1/3, so S1 = ST = 0.8 and 0.2
    and C has none."""
    from oopdrake.doe.sensitivity import sobol_indices

    table = face_centered_ccd(FACTORS)
    x = _coded(table)
    table["y"] = 2.0 * x["A"] + x["B"]
    fit = fit_response(table, LEVELS, "y", "linear")
    got = {i.factor: i for i in sobol_indices(fit.predict, LEVELS)}
    assert got["A"].first_order == pytest.approx(0.8, abs=0.02)
    assert got["B"].total == pytest.approx(0.2, abs=0.02)
    assert abs(got["C"].total) < 0.01
    table["y"] = 5.0
    with pytest.raises(UserError, match="does not vary"):
        sobol_indices(fit_response(table, LEVELS, "y", "linear").predict, LEVELS)


def _wobbled(table: pd.DataFrame, coefs: dict[str, float]) -> np.ndarray:
    """A known surface plus a small cubic 0.01·A·B·C, which is orthogonal to every quadratic
    model column on the CCD: the fits keep residuals, and a null term's estimate is zero."""
    x = _coded(table)
    y = coefs["Intercept"] + 0.0 * x["A"]
    for term, b in coefs.items():
        if term != "Intercept":
            parts = [term[:-2]] * 2 if term.endswith("^2") else term.split(":")
            y = y + b * np.prod([x[p] for p in parts], axis=0)
    return y + 0.01 * x["A"] * x["B"] * x["C"]


def test_backward_elimination_drops_the_null_terms_and_keeps_hierarchy():
    """C has no main effect but interacts with A: C stays (A:C needs it); B:C, B^2 and C^2
    are zero and go."""
    from oopdrake.doe.rsm import backward_elimination

    table = face_centered_ccd(FACTORS)
    table["y"] = _wobbled(table, {"Intercept": 2.0, "A": 1.0, "B": -0.8, "C": 0.0,
                                  "A:B": 0.5, "A:C": 0.6, "A^2": 0.9})
    fit = backward_elimination(table, LEVELS, "y")
    assert fit.terms == ["A", "B", "C", "A:B", "A:C", "A^2"]
    assert fit.coded["A:C"] == pytest.approx(0.6, abs=0.02)


def test_residual_diagnostics_match_their_formulas():
    """Leverage h = diag(X (X'X)⁻¹ X') sums to the number of coefficients; Cook's distance
    D = e² h / (p s² (1 − h)²)."""
    from oopdrake.doe.rsm import diagnostics

    table = face_centered_ccd(FACTORS)
    table["y"] = _wobbled(table, {"Intercept": 2.0, "A": 1.0, "B": -0.8, "A:B": 0.5})
    fit = fit_response(table, LEVELS, "y", "2fi")
    d = diagnostics(fit)
    x = _coded(table)
    cols = [np.ones(15), x["A"], x["B"], x["C"], x["A"] * x["B"], x["A"] * x["C"],
            x["B"] * x["C"]]
    X = np.column_stack(cols)
    h = np.einsum("ij,jk,ik->i", X, np.linalg.inv(X.T @ X), X)
    np.testing.assert_allclose(d.leverage, h)
    assert d.leverage.sum() == pytest.approx(7.0)
    e = table["y"].to_numpy() - X @ np.linalg.lstsq(X, table["y"].to_numpy(), rcond=None)[0]
    s2 = e @ e / (15 - 7)
    np.testing.assert_allclose(d.residual, e, atol=1e-12)
    np.testing.assert_allclose(d.cooks_distance, e**2 * h / (7 * s2 * (1 - h) ** 2), atol=1e-12)
    saturated = fit_response(full_factorial(FACTORS).assign(y=np.arange(8.0)), LEVELS, "y")
    with pytest.raises(UserError, match="no residual degrees of freedom"):
        diagnostics(saturated)
