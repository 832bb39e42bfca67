"""Tests for ``oopdrake fit`` (oopdrake.doe.fit_command), run in-process."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from oopdrake.doe import fit_command
from oopdrake.doe.fit_command import parse_factor
from oopdrake.errors import UserError

REFERENCE = Path(__file__).resolve().parents[1] / "reference"
RUNS_CSV = REFERENCE / "sid2s_doe_runs.csv"
STUDY_FACTORS = ["--factor", "A=1.4:9.0", "--factor", "B=14:50", "--factor", "C=0:0.01"]

PILOT_CSV = """\
run,label,T,C,K,yield
1,(1),160,20,1,60
2,a,180,20,1,72
3,b,160,40,1,54
4,ab,180,40,1,68
5,c,160,20,2,52
6,ac,180,20,2,83
7,bc,160,40,2,45
8,abc,180,40,2,80
"""
PILOT_FACTORS = ["--factor", "T=160:180", "--factor", "C=20:40", "--factor", "K=1:2"]


def _args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="oopdrake fit")
    fit_command.configure_parser(parser)
    return parser.parse_args(argv)


@pytest.fixture()
def pilot_csv(tmp_path: Path) -> Path:
    path = tmp_path / "pilot.csv"
    path.write_text(PILOT_CSV)
    return path


def test_json_output_on_study_table(capsys: pytest.CaptureFixture[str]) -> None:
    code = fit_command.run(_args([str(RUNS_CSV), *STUDY_FACTORS,
                                  "--response", "peak_rib_mm", "--json"]))
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["response"] == "peak_rib_mm"
    assert out["terms"] == ["A", "B", "C", "A:B", "A:C", "B:C", "A:B:C"]
    assert round(out["actual"]["Intercept"], 2) == pytest.approx(22.25, abs=0.011)
    assert round(out["actual"]["A"], 2) == 1.58
    assert round(out["actual"]["B"], 2) == -0.20
    assert round(out["actual"]["B:C"], 2) == 62.28
    assert out["residual_df"] == 0
    assert out["adj_r_squared"] is None and out["pred_r_squared"] is None
    assert out["r_squared"] == pytest.approx(1.0)
    assert {e["term"] for e in out["effects"]} == set(out["terms"])
    assert out["lenth"]["pse"] > 0 and out["lenth"]["me"] > out["lenth"]["pse"]


def test_text_output(pilot_csv: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert fit_command.run(_args([str(pilot_csv), *PILOT_FACTORS, "--response", "yield"])) == 0
    out = capsys.readouterr().out
    assert "Coded equation" in out and "Actual equation" in out
    assert "yield = 64.25 + 11.50·T − 2.500·C + 0.7500·K" in out  # BHH pilot-plant effects / 2
    assert "PSE = 2.25" in out
    assert "n/a" in out and "nan" not in out.lower()
    assert "R² = 1" in out


def test_terms_reduce_and_add_parents(pilot_csv: Path, capsys: pytest.CaptureFixture[str]):
    fit_command.run(_args([str(pilot_csv), *PILOT_FACTORS, "--response", "yield",
                           "--terms", "T+K+T:K", "--json"]))
    out = json.loads(capsys.readouterr().out)
    assert out["terms"] == ["T", "K", "T:K"]
    assert out["residual_df"] == 4
    assert out["adj_r_squared"] is not None and out["pred_r_squared"] is not None
    assert [row["source"] for row in out["anova"]][0] == "Model"
    assert round(out["coded"]["T:K"], 3) == 5.0  # TK effect 10 / 2

    with pytest.raises(UserError, match="not hierarchical"):
        fit_command.run(_args([str(pilot_csv), *PILOT_FACTORS, "--response", "yield",
                               "--terms", "T:K"]))
    fit_command.run(_args([str(pilot_csv), *PILOT_FACTORS, "--response", "yield",
                           "--terms", "T:K", "--add-parents", "--json"]))
    assert json.loads(capsys.readouterr().out)["terms"] == ["T", "K", "T:K"]

    fit_command.run(_args([str(pilot_csv), *PILOT_FACTORS, "--response", "yield",
                           "--reduce", "me", "--json"]))
    reduced = json.loads(capsys.readouterr().out)
    # |T| = 23 and |TK| = 10 exceed ME = 8.47; K comes back as a parent of T:K
    assert reduced["terms"] == ["T", "K", "T:K"]


@pytest.mark.parametrize(
    ("spec", "expected"),
    [("A=1.4:9.0", ("A", 1.4, 9.0)), ("x_2=-1:1e-3", ("x_2", -1.0, 0.001)),
     (" B = 14 : 50 ", ("B", 14.0, 50.0))],
)
def test_parse_factor(spec: str, expected: tuple) -> None:
    assert parse_factor(spec) == expected


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("A", "expected KEY=LOW:HIGH"),
        ("A=1.4", "expected KEY=LOW:HIGH"),
        ("=1:2", "expected KEY=LOW:HIGH"),
        ("A=1:2:3", "exactly two levels"),
        ("A=low:9", "LOW = 'low' is not a number"),
        ("A=1:", "HIGH = '' is not a number"),
        ("A=1:inf", "finite"),
        ("A=2:2", "LOW == HIGH"),
    ],
)
def test_malformed_factor(pilot_csv: Path, spec: str, match: str) -> None:
    with pytest.raises(UserError, match=match):
        fit_command.run(_args([str(pilot_csv), "--factor", spec, "--response", "yield"]))


def test_command_errors(tmp_path: Path, pilot_csv: Path) -> None:
    def run(csv: Path, *extra: str) -> int:
        return fit_command.run(_args([str(csv), *PILOT_FACTORS, *extra]))

    with pytest.raises(UserError, match="run table not found"):
        run(tmp_path / "missing.csv", "--response", "yield")
    with pytest.raises(UserError, match=r"no column 'strength' \(columns: run, label"):
        run(pilot_csv, "--response", "strength")
    with pytest.raises(UserError, match="no column 'Z'"):
        fit_command.run(_args([str(pilot_csv), "--factor", "T=160:180", "--factor", "K=1:2",
                               "--factor", "C=20:40", "--factor", "Z=0:1",
                               "--response", "yield"]))
    with pytest.raises(UserError, match="given more than once"):
        fit_command.run(_args([str(pilot_csv), "--factor", "T=160:180",
                               "--factor", "T=1:2", "--response", "yield"]))
    nan_csv = tmp_path / "nan.csv"
    nan_csv.write_text(PILOT_CSV.replace(",83\n", ",\n"))
    with pytest.raises(UserError, match=r"nan.csv: response column 'yield'.*row\(s\) 6"):
        run(nan_csv, "--response", "yield")
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(UserError, match="empty"):
        run(empty, "--response", "yield")
    header_only = tmp_path / "header.csv"
    header_only.write_text("T,C,K,yield\n")
    with pytest.raises(UserError, match="no runs"):
        run(header_only, "--response", "yield")
    with pytest.raises(UserError, match="is a directory"):
        run(tmp_path, "--response", "yield")
    with pytest.raises(UserError, match="alpha"):
        run(pilot_csv, "--response", "yield", "--alpha", "2")
    few = tmp_path / "few.csv"
    few.write_text("".join(PILOT_CSV.splitlines(keepends=True)[:5]))
    with pytest.raises(UserError, match="few.csv: .*4 runs but the model has 8"):
        run(few, "--response", "yield")


def test_parser_requires_factor_and_response(pilot_csv: Path) -> None:
    with pytest.raises(SystemExit):
        _args([str(pilot_csv), "--response", "yield"])
    with pytest.raises(SystemExit):
        _args([str(pilot_csv), *PILOT_FACTORS])
    with pytest.raises(SystemExit):  # --terms and --reduce exclude each other
        _args([str(pilot_csv), *PILOT_FACTORS, "--response", "yield", "--terms", "T",
               "--reduce", "me"])
