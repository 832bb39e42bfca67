"""The DoE report (oopdrake.doe.report, `oopdrake report`) and `oopdrake doe` input errors.

The report tests use a synthetic batch folder (runs.csv + design.json with known equations), so
they need no simulation; the report of a real batch is checked in test_doe_batch.py.
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oopdrake.cli import main
from oopdrake.doe.design import Factor, full_factorial
from oopdrake.doe.report import default_responses, read_batch, write_report

ROOT = Path(__file__).resolve().parents[1]
FREE = ROOT / "scenarios" / "free_deployment.yaml"
FACTORS = [Factor("A", "airbag.mass_flow_scale", 1.4, 9.0, "mass flow rate scale"),
           Factor("B", "airbag.strap_length_m", 0.14, 0.5, "strap length", "m"),
           Factor("C", "airbag.fabric_permeability", 0.0, 0.01, "fabric permeability")]
LEVELS = {f.key: (f.low, f.high) for f in FACTORS}
HIC_PCT = [50.0, 85.0, 120.0, 30.0, 79.9, 100.0, 10.0, 20.0]


def _y(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """A response with known actual-units coefficients."""
    return 10.0 + 2.0 * a - 30.0 * b + 500.0 * c + 1.5 * a * b


#: The actual-units coefficients of _y, by term.
ACTUAL = {"Intercept": 10.0, "A": 2.0, "B": -30.0, "C": 500.0, "A:B": 1.5, "A:C": 0.0,
          "B:C": 0.0, "A:B:C": 0.0}


def _coded_coefficients() -> dict[str, float]:
    """_y in coded factors x (v = c + h·x), worked out by hand: the intercept is _y at the
    centre, A's coefficient h_A·(2 + 1.5·c_B), B's h_B·(−30 + 1.5·c_A), C's 500·h_C, A:B's
    1.5·h_A·h_B, and no other interaction."""
    (ca, ha), (cb, hb), (cc, hc) = (((f.low + f.high) / 2, (f.high - f.low) / 2)
                                    for f in FACTORS)
    return {"Intercept": 10.0 + 2.0 * ca - 30.0 * cb + 500.0 * cc + 1.5 * ca * cb,
            "A": ha * (2.0 + 1.5 * cb), "B": hb * (-30.0 + 1.5 * ca), "C": 500.0 * hc,
            "A:B": 1.5 * ha * hb, "A:C": 0.0, "B:C": 0.0, "A:B:C": 0.0}


def _parse_equation(line: str) -> dict[str, float]:
    """``y = 15.80 + 9.424·A − 3.996·B …`` as term → coefficient (terms named like statsmodels)."""
    body = line.strip().strip("`").split("=", 1)[1].replace("−", "-").replace(" ", "")
    terms: dict[str, float] = {}
    for sign, number, factors in re.findall(r"([+-]?)([0-9.]+(?:e[+-]?[0-9]+)?)((?:·[A-Z])*)",
                                            body):
        name = ":".join(factors.strip("·").split("·")) if factors else "Intercept"
        terms[name] = float(sign + number)
    return terms


def _agree(shown: dict[str, float], known: dict[str, float]) -> bool:
    """The shown coefficients equal the known ones to the 4 significant digits printed (and
    the zero interactions print as round-off, below 1e-9 of the largest)."""
    scale = max(abs(v) for v in known.values())
    return set(shown) == set(known) and all(
        abs(shown[t] - v) <= max(5e-4 * abs(v), 1e-9 * scale) for t, v in known.items())


def kneel_md(md: str) -> str:
    """The Markdown section of configuration 'kneel'."""
    return md.split("## Configuration kneel")[1].split("## Configuration seated")[0]


def _config(name: str, failed: str | None = None) -> pd.DataFrame:
    table = full_factorial(FACTORS)
    rows = pd.DataFrame({
        "config": name, "label": table["label"], "std_order": table["std_order"],
        "run_order": table["std_order"], "A": table["A"], "B": table["B"], "C": table["C"],
        "status": "ok", "reason": "", "folder": [f"runs/{name}/{x}" for x in table["label"]],
    })
    rows["y"] = _y(rows["A"], rows["B"], rows["C"])
    rows["bag_time_to_full_s"] = np.where(rows["label"] == "c", np.nan, 0.02 - rows["A"] / 1e3)
    rows["bag_full_volume_m3"] = 0.00344
    rows["bag_mass_balance_rel_error"] = 1e-16
    rows["iarv_pct_hic15"] = HIC_PCT
    rows["max_iarv_pct"] = HIC_PCT
    rows["risk_ais3_head"] = np.asarray(HIC_PCT) / 1000.0
    rows["risk_ais3_joint"] = np.asarray(HIC_PCT) / 1000.0
    rows["risk_ais3_extrapolated"] = "head"
    rows["wall_time_s"] = 0.2
    if failed is not None:
        bad = rows["label"] == failed
        rows.loc[bad, "status"] = "failed"
        rows.loc[bad, "reason"] = "simulation failed at t = 0.01 s: test"
        rows.loc[bad, ["y", "bag_time_to_full_s", "bag_full_volume_m3", "iarv_pct_hic15",
                       "max_iarv_pct"]] = np.nan
    return rows


@pytest.fixture
def batch_dir(tmp_path: Path) -> Path:
    out = tmp_path / "batch"
    out.mkdir()
    runs = pd.concat([_config("kneel"), _config("seated", failed="ab")], ignore_index=True)
    runs.to_csv(out / "runs.csv", index=False)
    meta = {"design_file": "study.yaml", "center_points": 0, "overrides": ["duration_s=0.03"],
            "factors": [{"key": f.key, "field": f.field, "low": f.low, "high": f.high,
                         "name": f.name, "unit": f.unit} for f in FACTORS]}
    (out / "design.json").write_text(json.dumps(meta))
    return out


def test_default_responses_skip_timing_balances_and_iarv_percentages(batch_dir: Path) -> None:
    runs, factors, _ = read_batch(batch_dir)
    assert [f.label for f in factors] == ["A: mass flow rate scale", "B: strap length [m]",
                                          "C: fabric permeability"]
    # bag bookkeeping (deployment times, volumes) is fitted only on request (--response)
    assert default_responses(runs, factors) == ["y", "max_iarv_pct"]


def test_report_contents(batch_dir: Path) -> None:
    page = write_report(batch_dir, responses=["y", "bag_time_to_full_s", "bag_full_volume_m3",
                                              "max_iarv_pct"])
    assert page == batch_dir / "report.html"
    text = page.read_text(encoding="utf-8")
    md = (batch_dir / "report.md").read_text(encoding="utf-8")

    # equations: coded and actual, in both documents and in equations.csv, against the
    # coefficients of _y worked out by hand (coded: substitute v = centre + half-range·x)
    coded = _coded_coefficients()
    for kind, known in (("actual", ACTUAL), ("coded", coded)):
        shown = [_parse_equation(line) for line in md.splitlines()
                 if line.strip().strip("`").startswith("y = ")]
        assert any(_agree(eq, known) for eq in shown), (kind, shown)
    html_lines = [html.unescape(line) for line in text.splitlines() if "y = " in line]
    assert any(_agree(_parse_equation(line[line.index("y = "):].split("<")[0]), coded)
               for line in html_lines)
    equations = pd.read_csv(batch_dir / "equations.csv")
    assert list(equations.columns) == ["config", "response", "term", "coded", "actual"]
    counts = equations.groupby(["config", "response"]).size()
    assert counts.to_dict() == {("kneel", "max_iarv_pct"): 8, ("kneel", "y"): 8}
    y = equations[equations["response"] == "y"].set_index("term")
    assert y.index.tolist() == [
        "Intercept", "A", "B", "C", "A:B", "A:C", "B:C", "A:B:C"]
    for term, value in ACTUAL.items():
        assert y.loc[term, "actual"] == pytest.approx(value, abs=1e-6)
        assert y.loc[term, "coded"] == pytest.approx(coded[term], abs=1e-9)

    # figures: PNG files linked from the Markdown, the same images embedded in the HTML
    links = [part.split(")")[0] for part in md.split("](")[1:]]
    assert len(links) == 2 * 9  # y and max_iarv_pct: half-normal ... Sobol', cube
    for link in links:
        assert (batch_dir / link).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the HTML embeds the effects, contour, Sobol' and cube of each response, reduced (at most
    # 560 px, 64 colours), each linking its full-size file, and links the others
    embedded = [link for link in links if any(k in link for k in ("half_normal", "contour_",
                                                                   "sobol", "cube"))]
    assert len(embedded) == 2 * 4
    assert text.count('src="data:image/png;base64,') == len(embedded)
    assert 'src="figures/' not in text
    for link in links:
        assert f'href="{link}"' in text, link
    from PIL import Image
    for image in re.findall(r'src="data:image/png;base64,([^"]+)"', text):
        with Image.open(io.BytesIO(base64.b64decode(image))) as png:
            assert png.width <= 560 and png.mode == "P"
    for kind in ("half_normal", "pareto", "contour_", "surface_", "interaction_AB", "cube"):
        assert any(kind in link for link in links), kind

    # effects, Lenth and the model assumptions
    assert "% contribution" in md and "PSE =" in md and "ME =" in md
    assert "single-replicate 2³ full factorial" in md
    assert "no residual degrees of freedom" in md and "linear" in md
    assert "duration_s=0.03" in md

    # responses that cannot be fitted are reported with the reason
    assert "no value (NaN) in run(s) c" in md
    assert "Not fitted: the 7 runs with a value cannot estimate the saturated model" in md
    assert "Not fitted: constant over the design (0.00344)" in md
    # the failed run of 'seated' is listed and excluded
    seated = md.split("## Configuration seated")[1]
    assert "1 failed run(s), excluded from every fit" in seated
    assert "simulation failed at t = 0.01 s: test" in seated
    assert "Response y" in seated and "Not fitted" in seated.split("Response y")[1]

    # AIS3+ risk table, every value from an extrapolated curve marked
    assert "Probability of an AIS3+ injury" in kneel_md(md)
    assert "| 8.5 % * | 8.5 % * |" in kneel_md(md)  # run a: HIC 85 % of its IARV -> 0.085
    assert "extrapolation" in md

    # %IARV table with runs at >= 80 % and >= 100 % flagged
    assert 'class="warn">85 (≥80 %)' in text and 'class="over">120 (≥100 %)' in text
    assert 'class="over">100 (≥100 %)' in text and ">79.9<" in text
    kneel = md.split("## Configuration kneel")[1].split("## Configuration seated")[0]
    assert "Runs reaching 80–100 % of an IARV: a (hic15 85 %)." in kneel
    assert "Runs at or above 100 % of an IARV: b (hic15 120 %); ac (hic15 100 %)." in kneel


def test_report_command_and_response_option(batch_dir: Path, capsys) -> None:
    assert main(["report", str(batch_dir), "--response", "y"]) == 0
    assert f"report: {batch_dir / 'report.html'}" in capsys.readouterr().out
    equations = pd.read_csv(batch_dir / "equations.csv")
    assert set(equations["response"]) == {"y"}
    assert main(["report", str(batch_dir), "--response", "nonsense"]) == 2
    assert "--response nonsense: not in" in capsys.readouterr().err


def test_report_without_design_json_infers_the_factors(batch_dir: Path) -> None:
    (batch_dir / "design.json").unlink()
    runs, factors, _ = read_batch(batch_dir)
    assert [f.key for f in factors] == ["A", "B", "C"]
    for got, want in zip(factors, FACTORS, strict=True):
        assert (got.low, got.high) == pytest.approx((want.low, want.high))
    write_report(batch_dir, ["y"])
    assert "Response y" in (batch_dir / "report.md").read_text(encoding="utf-8")


def test_report_of_a_folder_without_runs_is_a_user_error(tmp_path: Path, capsys) -> None:
    assert main(["report", str(tmp_path)]) == 2
    assert "no runs.csv" in capsys.readouterr().err
    assert not (tmp_path / "report.html").exists()


# ----------------------------------------------------------------------------- doe input errors


GOOD_FACTORS = """\
  A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0}
  B: {field: airbag.strap_length_m, low: 0.14, high: 0.5}
"""


@pytest.mark.parametrize(("factors", "extra", "message"), [
    ("  A: {field: airbag.nonsense, low: 1.4, high: 9.0}\n", "", "airbag.nonsense"),
    ("  A: {field: nonsense, low: 1.4, high: 9.0}\n", "", "nonsense"),
    ("  {}\n", "", "factors is empty"),
    ("  A: {field: airbag.mass_flow_scale, low: 2.0, high: 2.0}\n", "", "low == high"),
    (GOOD_FACTORS.replace("high: 9.0", "high: 90.0"), "", "at the high corner"),
    (GOOD_FACTORS, "configurations: [missing.yaml]\n", "not found"),
    (GOOD_FACTORS, "configurations: []\n", "no configurations"),
    (GOOD_FACTORS, "overrides: [nonsense=1]\n", "unknown field 'nonsense'"),
])
def test_bad_design_exits_2_without_creating_the_folder(tmp_path: Path, capsys, factors: str,
                                                        extra: str, message: str) -> None:
    path = tmp_path / "design.yaml"
    body = "factors:\n" + factors if factors.strip() != "{}" else "factors: {}\n"
    if "configurations" not in extra:
        body += f"configurations: [{FREE}]\n"
    path.write_text(body + extra, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["doe", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("oopdrake: error: ") and message in err
    assert err.count("\n") == 1
    assert not out.exists()


def test_doe_option_errors(tmp_path: Path, capsys) -> None:
    design = ROOT / "scenarios" / "free_bag_doe.yaml"
    out = tmp_path / "out"
    assert main(["doe", str(design), "--out", str(out), "--workers", "0"]) == 2
    assert main(["doe", str(design), "--out", str(out), "--scheduler", "tcp://x:1",
                 "--local-cluster"]) == 2
    assert not out.exists()
    capsys.readouterr()
