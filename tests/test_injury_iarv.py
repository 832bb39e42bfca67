"""Dummy constants, IARV tables, percent-of-IARV, the CFC table and compute_criteria."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from oopdrake.injury import (
    CFC_CLASSES,
    CFC_FOR_CRITERION,
    DUMMY_CONSTANTS,
    IARVS,
    STANDARD_GRAVITY_MPS2,
    cfc_filter,
    compute_criteria,
    dummy_constants,
    hic,
    iarvs_for,
    nij,
    occipital_condyle_moment,
    percent_of_iarv,
    resultant,
    viscous_criterion,
)
from oopdrake.injury.iarv import METRIC_NAMES

DUMMIES = ("hiii_3yo", "hiii_6yo", "sid2s", "human_50m")


def test_study_table_6_values() -> None:
    # docs/study.md §6, columns HIII 3yo / HIII 6yo / SID-IIs.
    rows = {
        "hic15": (570, 723, 779),
        "nij": (1.0, 1.0, 1.0),
        "lower_neck_tension_n": (1130, 1490, 2070),
        "lower_neck_compression_n": (1380, 1820, 2520),
        "thorax_deflection_mm": (36, 40, 34),
        "thorax_deflection_rate_mps": (8.0, 8.5, 8.2),
    }
    for metric, values in rows.items():
        for dummy, value in zip(("hiii_3yo", "hiii_6yo", "sid2s"), values, strict=True):
            assert IARVS[dummy][metric] == value, (dummy, metric)
    intercepts = {
        "hiii_3yo": (2120, 2120, 68, 27),
        "hiii_6yo": (2800, 2800, 93, 37),
        "sid2s": (3880, 3880, 155, 61),
    }
    for dummy, (ft, fc, mf, me) in intercepts.items():
        c = DUMMY_CONSTANTS[dummy]
        assert (c.fzc_tension_n, c.fzc_compression_n) == (ft, fc)
        assert (c.myc_flexion_nm, c.myc_extension_nm) == (mf, me)


def test_fifty_male_values() -> None:
    iarv = IARVS["human_50m"]
    assert iarv["hic15"] == 700 and iarv["nij"] == 1.0 and iarv["thorax_deflection_mm"] == 63
    assert iarv["upper_neck_tension_n"] == 4170 and iarv["upper_neck_compression_n"] == 4000
    c = DUMMY_CONSTANTS["human_50m"]
    assert (c.fzc_tension_n, c.fzc_compression_n) == (6806, 6160)
    assert (c.myc_flexion_nm, c.myc_extension_nm) == (310, 135)


def test_vc_constants_study_section_8() -> None:
    want = {
        "hiii_3yo": (1.3, 0.122),
        "hiii_6yo": (1.3, 0.143),
        "human_50m": (1.3, 0.229),
        "sid2s": (1.0, 0.138),
    }
    for dummy, (sf, const) in want.items():
        c = dummy_constants(dummy)
        assert (c.vc_scale_factor, c.deformation_constant_m) == (sf, const)
        assert c.condyle_offset_m == 0.01778


def test_tables_cover_the_same_dummies_and_known_metrics() -> None:
    assert set(DUMMY_CONSTANTS) == set(IARVS) == set(DUMMIES)
    for table in IARVS.values():
        assert set(table) <= set(METRIC_NAMES)
        assert all(v > 0 for v in table.values())


def test_constants_are_frozen_and_tables_are_plain_dicts() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        DUMMY_CONSTANTS["sid2s"].vc_scale_factor = 2.0  # type: ignore[misc]
    assert json.loads(json.dumps(IARVS)) == IARVS  # serialisable as-is (summary.json)
    assert json.loads(json.dumps(CFC_FOR_CRITERION)) == CFC_FOR_CRITERION


def test_percent_of_iarv() -> None:
    metrics = {"hic15": 285.0, "nij": 0.9, "thorax_deflection_mm": 18.0, "not_a_metric": 5.0}
    out = percent_of_iarv(metrics, "hiii_3yo")
    assert out == {
        "iarv_pct_hic15": pytest.approx(50.0),
        "iarv_pct_nij": pytest.approx(90.0),
        "iarv_pct_thorax_deflection_mm": pytest.approx(50.0),
        "max_iarv_pct": pytest.approx(90.0),
    }
    assert percent_of_iarv({"vc_mps": 0.5}, "human_50m")["max_iarv_pct"] == pytest.approx(50.0)
    assert percent_of_iarv({"vc_mps": 0.5}, "hiii_3yo") == {}  # no VC IARV for the 3yo


def test_unknown_dummy_lists_known_names() -> None:
    for call in (
        lambda: percent_of_iarv({}, "hiii_10yo"),
        lambda: iarvs_for("hiii_10yo"),
        lambda: dummy_constants("hiii_10yo"),
        lambda: compute_criteria({}, "hiii_10yo", 1e-4),
    ):
        with pytest.raises(ValueError, match="hiii_10yo") as err:
            call()
        for name in DUMMIES:
            assert name in str(err.value)


def test_percent_of_iarv_rejects_non_finite() -> None:
    with pytest.raises(ValueError, match="hic15"):
        percent_of_iarv({"hic15": float("nan")}, "sid2s")


def test_cfc_table() -> None:
    assert CFC_FOR_CRITERION["hic15"] == 1000
    assert CFC_FOR_CRITERION["upper_neck_tension_n"] == 1000
    assert CFC_FOR_CRITERION["lower_neck_compression_n"] == 1000
    assert CFC_FOR_CRITERION["nij"] == 600
    for m in ("thorax_deflection_mm", "thorax_deflection_rate_mps", "vc_mps"):
        assert CFC_FOR_CRITERION[m] == 180
    assert set(CFC_FOR_CRITERION.values()) <= set(CFC_CLASSES)
    assert set(METRIC_NAMES) <= set(CFC_FOR_CRITERION)


def _channels(n: int = 4000, dt: float = 5e-5) -> tuple[dict[str, np.ndarray], np.ndarray]:
    t = np.arange(n) * dt
    bump = np.exp(-(((t - 0.05) / 0.008) ** 2))
    rng = np.random.default_rng(5)
    noise = rng.normal(0, 1, n)
    return {
        "head_ax_mps2": 400 * bump + 5 * noise,
        "head_ay_mps2": -250 * bump,
        "head_az_mps2": 100 * bump,
        "upper_neck_fx_n": 300 * bump,
        "upper_neck_fz_n": 900 * bump - 200 * np.exp(-(((t - 0.12) / 0.01) ** 2)),
        "upper_neck_my_nm": -20 * bump + 0.5 * noise,
        "lower_neck_fz_n": -700 * bump,
        "thorax_deflection_m": 0.02 * bump,
        "rib_deflection_m.1": 0.015 * bump,
        "rib_deflection_m.4": 0.025 * np.exp(-(((t - 0.06) / 0.006) ** 2)),
    }, t


def test_compute_criteria_matches_the_single_functions() -> None:
    dt = 5e-5
    ch, t = _channels(dt=dt)
    c = DUMMY_CONSTANTS["sid2s"]
    out = compute_criteria(ch, "sid2s", dt)

    a = resultant(
        *(cfc_filter(ch[k], dt, 1000) for k in ("head_ax_mps2", "head_ay_mps2", "head_az_mps2"))
    )
    h15 = hic(t, a / STANDARD_GRAVITY_MPS2, 0.015)
    assert out["hic15"] == pytest.approx(h15.value, rel=1e-12)
    assert (out["hic15_t1_s"], out["hic15_t2_s"]) == (h15.t1_s, h15.t2_s)
    assert out["hic36"] >= out["hic15"]

    mocy = occipital_condyle_moment(
        cfc_filter(ch["upper_neck_my_nm"], dt, 600),
        cfc_filter(ch["upper_neck_fx_n"], dt, 600),
        c.condyle_offset_m,
    )
    ref = nij(cfc_filter(ch["upper_neck_fz_n"], dt, 600), mocy, 3880, 3880, 155, 61)
    assert out["nij"] == pytest.approx(ref.value, rel=1e-12)
    assert out["nij_mode"] == ref.mode
    assert out["nij_t_s"] == pytest.approx(t[ref.t_index])

    # smooth channels: filtering barely changes the peaks
    assert out["upper_neck_tension_n"] == pytest.approx(900, rel=1e-3)
    assert out["upper_neck_compression_n"] == pytest.approx(200, rel=1e-2)
    assert out["lower_neck_tension_n"] == 0.0
    assert out["lower_neck_compression_n"] == pytest.approx(700, rel=1e-3)
    assert out["thorax_deflection_mm"] == pytest.approx(25.0, rel=1e-3)  # rib 4 is largest
    assert out["peak_rib_deflection_mm"] == pytest.approx(25.0, rel=1e-3)
    assert out["peak_rib_deflection_mm.1"] == pytest.approx(15.0, rel=1e-3)
    vc4 = viscous_criterion(t, cfc_filter(ch["rib_deflection_m.4"], dt, 180), 1.0, 0.138)
    assert out["vc_mps.4"] == pytest.approx(vc4.value_mps, rel=1e-12)
    vc_sternum = viscous_criterion(t, cfc_filter(ch["thorax_deflection_m"], dt, 180), 1.0, 0.138)
    assert out["vc_mps"] == max(out["vc_mps.1"], out["vc_mps.4"], vc_sternum.value_mps)
    assert out["vc_mps"] == out["vc_mps.4"] > vc_sternum.value_mps
    assert out["chest_compression_pct"] == pytest.approx(100 * 0.025 / 0.138, rel=1e-3)

    pct = percent_of_iarv(out, "sid2s")
    assert pct["iarv_pct_hic15"] == pytest.approx(100 * out["hic15"] / 779)
    assert "iarv_pct_vc_mps.4" not in pct


def test_compute_criteria_moment_at_condyle_channel() -> None:
    dt = 5e-5
    ch, _ = _channels(dt=dt)
    mocy = ch["upper_neck_my_nm"] - 0.01778 * ch["upper_neck_fx_n"]
    direct = {"upper_neck_fz_n": ch["upper_neck_fz_n"], "upper_neck_mocy_nm": mocy}
    via_load_cell = {k: ch[k] for k in ("upper_neck_fz_n", "upper_neck_fx_n", "upper_neck_my_nm")}
    a = compute_criteria(direct, "hiii_6yo", dt)["nij"]
    b = compute_criteria(via_load_cell, "hiii_6yo", dt)["nij"]
    assert a == pytest.approx(b, rel=1e-9)


def test_compute_criteria_only_what_is_given() -> None:
    dt = 5e-5
    ch, _ = _channels(dt=dt)
    out = compute_criteria({"lower_neck_fz_n": ch["lower_neck_fz_n"]}, "hiii_3yo", dt)
    assert set(out) == {"lower_neck_tension_n", "lower_neck_compression_n"}
    assert compute_criteria({}, "hiii_3yo", dt) == {}


@pytest.mark.parametrize(
    ("channels", "match"),
    [
        ({"head_acc_x": np.zeros(100)}, "unknown channel 'head_acc_x'"),
        ({"head_ax_mps2": np.zeros(100), "head_ay_mps2": np.zeros(100)}, "head_az_mps2"),
        ({"upper_neck_my_nm": np.zeros(100), "upper_neck_fz_n": np.zeros(100)}, "upper_neck_fx_n"),
        ({"upper_neck_mocy_nm": np.zeros(100)}, "upper_neck_fz_n"),
        ({"lower_neck_fz_n": np.zeros(100), "thorax_deflection_m": np.zeros(99)}, "same length"),
        ({"lower_neck_fz_n": [0.0, 1.0, np.nan, 0.0, 0.0, 0.0]}, "lower_neck_fz_n"),
    ],
)
def test_compute_criteria_bad_channels(channels: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        compute_criteria(channels, "hiii_3yo", 5e-5)


def test_compute_criteria_rejects_low_sampling_rate_naming_the_channel() -> None:
    with pytest.raises(ValueError, match="head_ax_mps2.*sampling rate"):
        ch = {k: np.zeros(100) for k in ("head_ax_mps2", "head_ay_mps2", "head_az_mps2")}
        compute_criteria(ch, "hiii_3yo", 2e-4)  # 5 kHz < 10 kHz for CFC 1000
