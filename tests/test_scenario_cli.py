"""Scenario loading, `--set` overrides, user errors and the `oopdrake run` results folder."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from oopdrake.bag.layout import BagLayout
from oopdrake.cli import main
from oopdrake.errors import UserError
from oopdrake.gas.inflator import reference_curve
from oopdrake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
FREE = "scenarios/free_deployment.yaml"


def test_free_deployment_loads_with_study_values():
    s = load_scenario(FREE)
    assert (s.airbag.mass_flow_scale, s.airbag.strap_length_m, s.airbag.fabric_permeability) == (
        5.2, 0.18, 0.005)
    assert s.airbag.panel_rows * s.airbag.panel_cols >= 12


def test_set_overrides_nested_fields():
    s = load_scenario(FREE, ["airbag.mass_flow_scale=9.0", "airbag.module_pose.xyz_m=[0, 0, 1]",
                             "duration_s=0.01"])
    assert s.airbag.mass_flow_scale == 9.0
    assert s.airbag.module_pose.xyz_m == [0.0, 0.0, 1.0]
    assert s.duration_s == 0.01


@pytest.mark.parametrize(("override", "message"), [
    ("airbag.fabric_permeability=-0.1", "airbag.fabric_permeability"),
    ("airbag.fabric_permeability=1.5", "airbag.fabric_permeability"),
    ("airbag.mass_flow_scale=0", "airbag.mass_flow_scale"),
    ("airbag.mass_flow_scale=-2", "airbag.mass_flow_scale"),
    ("airbag.strap_length_m=0", "airbag.strap_length_m"),
    ("airbag.strap_length_m=-0.1", "airbag.strap_length_m"),
    ("airbag.panel_rows=0", "airbag.panel_rows"),
    ("airbag.panel_cols=0", "airbag.panel_cols"),
    ("duration_s=0", "duration_s"),
    ("plant.time_step=0.1", "plant.time_step"),
    ("airbag.nonsense=1", "airbag.nonsense"),
    ("nonsense=1", "nonsense"),
    ("airbag.mass_flow_scale=abc", "mass_flow_scale"),
    ("plant.discrete_contact_approximation=euler", "plant.discrete_contact_approximation"),
    ("plant.contact_model=magic", "plant.contact_model"),
    ("plant.use_sampled_output_ports=3", "plant.use_sampled_output_ports"),
    ("plant.stiction_tolerance=0", "plant.stiction_tolerance"),
    ("plant.nonsense=1", "plant.nonsense"),
    ("time_step_s=1e-4", "it is now plant.time_step"),
    ("dummyless", "dotted.key=value"),
])
def test_bad_values_are_user_errors_naming_the_field(override, message):
    with pytest.raises(UserError, match=message.replace(".", r"\.")):
        load_scenario(FREE, [override])


@pytest.mark.parametrize(("text", "message"), [
    ("", "empty"),
    ("- 1\n- 2\n", "mapping"),
    ("duration_s: [0.1\n", "YAML syntax error"),
    ("airbag: 3\n", "airbag"),
    ("duration_s: fast\n", "duration_s"),
    ("airbag: {strap: 0.1}\n", "airbag.strap"),
])
def test_bad_files_are_user_errors(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(UserError, match=message):
        load_scenario(path)


def test_missing_file_is_a_user_error(tmp_path):
    with pytest.raises(UserError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.yaml")


def test_layout_and_curve_reject_bad_parameters():
    with pytest.raises(UserError, match="rows and cols"):
        BagLayout(rows=0)
    with pytest.raises(UserError, match="strap_length_m"):
        BagLayout(strap_length_m=0.0)
    with pytest.raises(UserError):
        reference_curve().scaled(0.0)
    with pytest.raises(UserError):
        reference_curve().scaled(-1.0)


def test_layout_geometry_of_the_study_bag():
    layout = BagLayout(rows=3, cols=4)  # one panel per strap, as the study's twelve
    assert layout.full_volume_m3 == pytest.approx(3.44e-3, rel=1e-12)
    assert layout.n_panels == 12
    q = [0.1] * 12
    assert layout.volume_m3(q) == pytest.approx(layout.footprint_area_m2 * 0.1)
    perimeter = 2 * (layout.width_m + layout.height_m)
    assert layout.fabric_area_m2(q) == pytest.approx(layout.footprint_area_m2 + perimeter * 0.1)
    # One panel pushed in by 5 cm exposes 4 inner side walls (it is an interior panel).
    q[5] = 0.05
    a, b = layout.panel_width_m, layout.panel_height_m
    assert layout.fabric_area_m2(q) == pytest.approx(
        layout.footprint_area_m2 + perimeter * 0.1 + 0.05 * 2 * (a + b))


def test_cli_run_writes_summary_channels_and_plot(tmp_path):
    out = tmp_path / "fd"
    code = main(["run", FREE, "--out", str(out), "--set", "duration_s=0.025"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "free_deployment"
    assert summary["status"] == "ok"
    assert summary["parameters"]["airbag"]["mass_flow_scale"] == 5.2
    for key in ("bag_peak_pressure_pa", "bag_time_to_full_s", "bag_full_volume_m3",
                "bag_mass_balance_rel_error", "bag_energy_balance_rel_error", "wall_time_s"):
        assert isinstance(summary["metrics"][key], float), key
    channels = pd.read_parquet(out / "channels.parquet")
    assert channels["time_s"].iloc[-1] == pytest.approx(0.025, abs=1e-9)
    # stored compactly: time in float64, every channel in float32 (the metrics come from the
    # float64 channels, so they agree to float32's 7 digits), no per-panel channels
    assert channels["time_s"].dtype == "float64"
    assert (channels.drop(columns="time_s").dtypes == "float32").all()
    assert not [c for c in channels.columns if c.startswith("panel_")]
    assert channels["bag_pressure_pa"].max() == pytest.approx(
        summary["metrics"]["bag_peak_pressure_pa"], rel=1e-7)
    assert (out / "bag.png").stat().st_size > 10_000
    assert not (out / "isomme").exists()  # ISO-MME on request (--isomme)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp leftovers
    # on request, every panel's travel and velocity too: 2 × 130 more columns
    assert main(["run", FREE, "--out", str(tmp_path / "all"), "--all-channels", "--set",
                 "duration_s=0.002"]) == 0
    every = pd.read_parquet(tmp_path / "all" / "channels.parquet")
    panels = [c for c in every.columns if c.startswith("panel_")]
    # Travel, velocity and contact patch area of every panel.
    assert len(panels) == 3 * BagLayout().n_panels and len(every.columns) == len(
        channels.columns) + len(panels)


@pytest.mark.parametrize("args", [
    ["run", "missing.yaml"],
    ["run", FREE, "--set", "airbag.fabric_permeability=2"],
    ["run", FREE, "--set", "airbag.unknown=2"],
])
def test_cli_user_errors_exit_2_with_one_line_and_no_output(tmp_path, args):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "oopdrake.cli", *args, "--out", str(out)],
                          capture_output=True, text=True, cwd=Path(__file__).parents[1])
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_out_that_is_a_file_is_a_user_error(tmp_path, capsys):
    target = tmp_path / "file.txt"
    target.write_text("keep me")
    assert main(["run", FREE, "--out", str(target)]) == 2
    assert "--out" in capsys.readouterr().err
    assert target.read_text() == "keep me"


def test_the_plant_is_drakes_config_with_this_projects_defaults():
    """``plant`` is Drake's MultibodyPlantConfig: every one of its fields is settable and has
    its allowed values here (a field a newer Drake adds fails this test until it does), the
    ones a file leaves out keep the project's defaults, and the run's plant gets them."""
    from pydrake.multibody.plant import MultibodyPlantConfig

    from oopdrake.scenario import PLANT_FIELDS, scenario_parameters

    assert set(PLANT_FIELDS) == {f.name for f in MultibodyPlantConfig.__fields__}
    s = load_scenario(FREE, ["plant.time_step=1e-4"])
    assert isinstance(s.plant, MultibodyPlantConfig)
    assert (s.plant.time_step, s.plant.discrete_contact_approximation,
            s.plant.contact_model) == (1e-4, "similar", "hydroelastic_with_fallback")
    assert scenario_parameters(s)["plant"]["time_step"] == 1e-4
    from oopdrake.simulate import build_diagram

    assert build_diagram(s).plant.time_step() == 1e-4


def test_exponent_numbers_without_a_dot_are_numbers(tmp_path):
    """YAML 1.1 reads 1e-4 as a string; a scenario field that wants a number gets 1e-4."""
    path = tmp_path / "s.yaml"
    path.write_text("plant: {time_step: 1e-4}\nairbag: {module_pose: {xyz_m: [1e-3, 0, 2]}}\n")
    s = load_scenario(path, ["duration_s=5e-2"])
    assert (s.plant.time_step, s.duration_s) == (1e-4, 5e-2)
    assert s.airbag.module_pose.xyz_m == [1e-3, 0.0, 2.0]


def test_docs_scenario_md_is_the_schema_the_code_checks(capsys):
    """docs/scenario.md is `oopdrake schema`'s output: every field's range is written once, in
    oopdrake/scenario.py, and the page, the check and its message all come from it."""
    assert main(["schema"]) == 0
    page = capsys.readouterr().out
    assert (ROOT / "docs" / "scenario.md").read_text(encoding="utf-8") == page
    row = next(line for line in page.splitlines() if line.startswith("| `airbag.strap_length_m`"))
    assert "[0.02, 1]" in row
    with pytest.raises(UserError, match=r"airbag\.strap_length_m = 1\.5 is outside \[0\.02, 1\]"):
        load_scenario(ROOT / "scenarios" / "free_deployment.yaml",
                      ["airbag.strap_length_m=1.5"])
    with pytest.raises(UserError, match=r"airbag\.vents\[0\]\.discharge_coefficient = 0(\.0)? is "
                                        r"outside \(0, 1\]"):
        load_scenario(ROOT / "scenarios" / "free_deployment.yaml",
                      ["airbag.vents=[{area_m2: 0.001, discharge_coefficient: 0}]"])
