"""Every scenario file runs; the TWG runs give finite injury metrics; Heidelberg is calibrated."""

from __future__ import annotations

import json
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oopdrake.cli import main
from oopdrake.scenario import load_scenario
from oopdrake.simulate import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
RUN_FILES = [p for p in SCENARIOS if not p.name.endswith("_doe.yaml")]
TWG = ["twg_3_3_3_2_hiii3yo", "twg_3_3_3_5_hiii6yo", "twg_3_3_3_6_sid2s"]
HALLMAN_COMPRESSION_PCT, HALLMAN_VC_MPS = 21.8, 0.86


def _pool() -> ProcessPoolExecutor:
    """Two fresh processes (the CI machine's two cores) for a fixture's independent runs."""
    return ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"))


#: The scenarios the ``twg_runs`` fixture runs in full (their status is asserted there).
FULL_RUNS = (*TWG, "free_deployment")


def test_every_scenario_file_is_run_by_a_test():
    """Each scenario file is run in full by ``twg_runs`` or smoke-tested below."""
    smoked = {p.stem for p in RUN_FILES if p.stem not in FULL_RUNS}
    assert smoked | set(FULL_RUNS) == {p.stem for p in RUN_FILES}
    assert set(FULL_RUNS) <= {p.stem for p in RUN_FILES}


@pytest.mark.parametrize("path", [p for p in RUN_FILES if p.stem not in FULL_RUNS],
                         ids=lambda p: p.stem)
def test_every_scenario_parses_and_runs_a_smoke_duration(path):
    """Menagerie-style smoke test: 5 ms past the fire time, no failure, finite channels (the
    scenarios ``twg_runs`` runs in full share that run instead)."""
    scenario = load_scenario(path)
    result = run_scenario(load_scenario(path, [
        f"duration_s={scenario.airbag.fire_time_s + 0.005}"]))
    assert result.status == "ok", result.reason
    assert np.isfinite(result.channels.to_numpy()).all()
    assert result.channels["bag_pressure_pa"].iloc[-1] > 101_300  # the inflator has fired


@pytest.fixture(scope="module")
def twg_runs(tmp_path_factory):
    """The three full TWG runs through the CLI (results folders)."""
    out = tmp_path_factory.mktemp("twg")
    argv = [["run", str(ROOT / "scenarios" / f"{name}.yaml"), "--out", str(out / name),
             "--isomme"] for name in FULL_RUNS]
    with _pool() as pool:
        assert list(pool.map(main, argv)) == [0] * len(FULL_RUNS)
    return out


@pytest.mark.parametrize("name", TWG)
def test_twg_runs_give_finite_injury_metrics(twg_runs, name):
    summary = json.loads((twg_runs / name / "summary.json").read_text())
    assert summary["status"] == "ok"
    m = summary["metrics"]
    for key in ("hic15", "hic36", "nij", "upper_neck_tension_n", "upper_neck_compression_n",
                "lower_neck_tension_n", "lower_neck_compression_n", "thorax_deflection_mm",
                "thorax_deflection_rate_mps", "vc_mps", "chest_compression_pct",
                "bag_peak_pressure_pa", "bag_time_to_deployed_s", "max_iarv_pct",
                "wall_time_s"):
        assert isinstance(m[key], float) and math.isfinite(m[key]), key
    assert m["nij_mode"] in ("NTE", "NTF", "NCE", "NCF")
    # AIS3+ risks from the NCAP curves; none of these dummies has a published curve for its
    # head or thorax, so those probabilities are marked extrapolated
    for region in ("head", "neck", "chest", "joint"):
        assert 0.0 <= m[f"risk_ais3_{region}"] <= 1.0, region
    assert m["risk_ais3_joint"] >= max(m[f"risk_ais3_{r}"] for r in ("head", "neck", "chest"))
    assert {"head", "chest"} <= set(m["risk_ais3_extrapolated"].split(","))
    assert m["hic36"] >= m["hic15"] >= 0.0
    assert m["max_iarv_pct"] == max(v for k, v in m.items() if k.startswith("iarv_pct_"))
    # The bag touched the occupant and was held back by it: when the same bag deploying free
    # (scenarios/free_deployment.yaml, same inflator, straps and fabric) is full, the panels
    # the occupant covers are stopped on its body a few cm from the module, so the panel
    # column in the vehicle holds at least 10 % less gas volume (the lobes the held-back face
    # spreads beside the occupant, oopdrake.bag.spill, are counted apart: they are gas that
    # went sideways because the face could not go on).
    assert m["bag_max_blocked_area_m2"] > 1e-3
    free = json.loads((twg_runs / "free_deployment" / "summary.json").read_text())
    same = ("mass_flow_scale", "strap_length_m", "fabric_permeability", "panel_rows",
            "panel_cols", "footprint_width_m", "footprint_height_m")
    assert all(free["parameters"]["airbag"][k] == summary["parameters"]["airbag"][k]
               for k in same)
    free_ch = pd.read_parquet(twg_runs / "free_deployment" / "channels.parquet")
    t_full = free["metrics"]["bag_time_to_full_s"]
    v_free = np.interp(t_full, free_ch["time_s"] - free["parameters"]["airbag"]["fire_time_s"],
                       free_ch["bag_volume_m3"])
    ch = pd.read_parquet(twg_runs / name / "channels.parquet")
    airbag = summary["parameters"]["airbag"]
    column = ch["bag_volume_m3"] - ch["bag_spill_volume_m3"]
    v_here = np.interp(t_full, ch["time_s"] - airbag["fire_time_s"], column)
    assert v_here < 0.9 * v_free, (v_here, v_free)
    assert ch["bag_spill_volume_m3"].max() > 0.0  # and it spread sideways round the occupant
    # docs/study.md §3: in the vehicle the bag reaches full deployment between 20 and 35 ms.
    assert 0.020 <= m["bag_time_to_deployed_s"] <= 0.035
    # The folded pack is held in its module while the occupant settles: every panel is at
    # its folded depth when the inflator fires (free, the pack of the SID-IIs run collapsed).
    # (The mean and the largest panel travel both at the folded depth: every panel is there.)
    before = ch[ch["time_s"] <= airbag["fire_time_s"] + 1e-9]
    folded = np.float32(airbag["initial_depth_m"])  # channels are stored in float32
    assert len(before) > 100
    assert np.all(before["bag_max_travel_m"] == folded)
    assert np.all(before["bag_mean_travel_m"] == folded)
    if name.endswith("sid2s"):
        for key in ("rib_upper_deflection_mm", "rib_middle_deflection_mm",
                    "rib_lower_deflection_mm", "peak_rib_deflection_mm"):
            assert math.isfinite(m[key]), key
        assert m["peak_rib_deflection_mm"] == max(m["rib_upper_deflection_mm"],
                                                  m["rib_middle_deflection_mm"],
                                                  m["rib_lower_deflection_mm"])
        assert m["peak_rib_deflection_mm"] > 2.0  # the bag really loads her ribs
    for png in ("bag.png", "head.png", "neck.png", "deflections.png"):
        assert (twg_runs / name / png).stat().st_size > 10_000


@pytest.mark.parametrize("name", TWG)
def test_twg_isomme_export_reads_back_with_pyisomme(twg_runs, name, piso):
    folder = twg_runs / name / "isomme"
    (mme,) = folder.glob("*.mme")
    test = piso.Isomme().read(str(mme))
    codes = [str(c.code) for c in test.channels]
    dummy_code = {"hiii3yo": "Y6", "hiii6yo": "Y7", "sid2s": "S2"}[name.rsplit("_", 1)[1]]
    assert all(len(c) == 16 for c in codes)
    assert any(c[10:12] == dummy_code and "HEAD" in c for c in codes)
    channels = pd.read_parquet(twg_runs / name / "channels.parquet")
    head = next(c for c in test.channels if "HEAD" in str(c.code) and str(c.code)[14] == "X")
    assert len(head.data) == len(channels)


def _impulses(metrics: dict) -> dict[str, float]:
    """The bag's axial impulse on each occupant region, N·s."""
    return {k[len("bag_impulse_"):-len("_ns")]: v for k, v in metrics.items()
            if k.startswith("bag_impulse_")}


def test_sid2s_bag_loads_her_ribs_not_her_arm(twg_runs):
    """TWG 3.3.3.6: her ribs are fully exposed, the struck-side arm stretched out of the bag's
    path above the module. The bag's impulse then goes into the thorax and abdomen, and the
    arm takes less than either (when the arm fell into the path it took 2.9 kN, each rib
    0.06-0.3 kN)."""
    m = json.loads((twg_runs / "twg_3_3_3_6_sid2s" / "summary.json").read_text())["metrics"]
    impulse = _impulses(m)
    total = sum(impulse.values())
    assert total > 1.0  # N·s: the bag did strike her
    assert impulse["thorax"] + impulse["abdomen"] >= 0.8 * total
    assert impulse["arms"] < min(impulse["thorax"], impulse["abdomen"])


@pytest.mark.xfail(strict=True, reason=(
    "known disagreement since the side-wall spill (issue 16): her nominal ribs deflect 21.1 mm "
    "at 3.0 m/s, under the cadavers' 3.7 m/s (5.8 m/s as a column): the lobes open along the "
    "edge her torso holds, 1.76 L. README 'Known limitations', docs/fidelity.md"))
def test_sid2s_ribs_deflect_at_the_rate_of_a_struck_cadaver_thorax(twg_runs):
    """A thorax struck directly by a deploying torso bag deflects at 3.7-12.7 m/s (Hallman et
    al. 2010, stationary post-mortem subjects); the study's SID-IIs runs, 3.8-7.2 m/s."""
    m = json.loads((twg_runs / "twg_3_3_3_6_sid2s" / "summary.json").read_text())["metrics"]
    assert 3.7 <= m["thorax_deflection_rate_mps"] <= 12.7


def test_hiii3yo_sternum_deflects(twg_runs):
    """TWG 3.3.3.2 measures the chest of the 3yo: the bag strikes its sternum, which deflects
    measurably (more than 5 mm, a tenth of its travel) and at a cadaver-like rate."""
    m = json.loads((twg_runs / "twg_3_3_3_2_hiii3yo" / "summary.json").read_text())["metrics"]
    assert m["thorax_deflection_mm"] > 5.0
    assert m["thorax_deflection_rate_mps"] > 1.0
    impulse = _impulses(m)
    assert impulse["thorax"] >= 0.5 * sum(impulse.values())


def _hiii3yo_corner(levels: tuple[float, float, float]) -> dict:
    """The 3yo's metrics at one design point, 40 ms past firing, on a coarse grid and step
    (contact is a matter of geometry and bag depth, which they resolve)."""
    a, b, c = levels
    return run_scenario(load_scenario(
        ROOT / "scenarios" / "twg_3_3_3_2_hiii3yo.yaml",
        ["duration_s=0.14", "plant.time_step=1e-4", "airbag.panel_rows=6", "airbag.panel_cols=8",
         f"airbag.mass_flow_scale={a}", f"airbag.strap_length_m={b}",
         f"airbag.fabric_permeability={c}"])).metrics


@pytest.fixture(scope="module")
def hiii3yo_corners():
    """The 3yo at the eight corners of the study's design (two processes)."""
    corners = [(a, b, c) for a in (1.4, 9.0) for b in (0.14, 0.50) for c in (0.0, 0.01)]
    with _pool() as pool:
        return dict(zip(corners, pool.map(_hiii3yo_corner, corners), strict=True))


def test_hiii3yo_thorax_is_struck_at_every_design_point(hiii3yo_corners):
    """Kneeling against the seat back with its sternum in front of the module, the child's
    thorax takes the bag at every design point, from the weakest inflator to the strongest
    and from 14 to 50 cm straps (before, the bag passed under the sternum in six of eight)."""
    for levels, m in hiii3yo_corners.items():
        impulse = _impulses(m)
        assert m["bag_peak_load_thorax_n"] > 100.0, levels
        assert impulse["thorax"] >= 0.5 * sum(impulse.values()), levels


def _heidelberg(gap_cm: float):
    pose = f"occupant.pose.xyz_m=[0.0, {-gap_cm / 100:.3f}, 0.521]"
    return run_scenario(load_scenario(ROOT / "scenarios" / "heidelberg.yaml", [pose])).metrics


@pytest.fixture(scope="module")
def heidelberg_sweep():
    """The Heidelberg test at four gaps (two processes)."""
    gaps = (2.0, 8.0, 14.0, 26.0)
    with _pool() as pool:
        return dict(zip(gaps, pool.map(_heidelberg, gaps), strict=True))


def test_heidelberg_at_2cm_matches_hallman(heidelberg_sweep):
    """docs/study.md §7: peak chest compression 21.8 % and peak VC 0.86 m/s, each within 10 %."""
    m = heidelberg_sweep[2.0]
    assert abs(m["chest_compression_pct"] / HALLMAN_COMPRESSION_PCT - 1.0) <= 0.10
    assert abs(m["vc_mps"] / HALLMAN_VC_MPS - 1.0) <= 0.10


def test_heidelberg_compression_falls_with_distance_and_contact_is_lost(heidelberg_sweep):
    gaps = sorted(heidelberg_sweep)
    compression = [heidelberg_sweep[g]["chest_compression_pct"] for g in gaps]
    vc = [heidelberg_sweep[g]["vc_mps"] for g in gaps]
    assert all(a > b for a, b in zip(compression[:-1], compression[1:], strict=True))
    assert all(a > b for a, b in zip(vc[:-1], vc[1:], strict=True))
    assert heidelberg_sweep[26.0]["bag_max_blocked_area_m2"] < 1e-5  # no contact at 26 cm
    assert heidelberg_sweep[2.0]["bag_max_blocked_area_m2"] > 1e-2


def test_a_diverging_run_is_recorded_as_failed(tmp_path, monkeypatch, capsys):
    """A solver failure ends with status failed, the reason, exit 1 and a complete folder."""
    from oopdrake.gas.model import GasModel

    original = GasModel.step

    def diverge(self, t_s, x, *args, **kwargs):
        x_next = original(self, t_s, x, *args, **kwargs)
        return x_next * np.nan if t_s > 0.01 else x_next

    monkeypatch.setattr(GasModel, "step", diverge)
    out = tmp_path / "failed"
    code = main(["run", "scenarios/free_deployment.yaml", "--out", str(out),
                 "--set", "duration_s=0.02"])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert "non-physical" in summary["reason"]
    assert (out / "channels.parquet").is_file()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
