"""AIS3+ risk curves (oopdrake.injury.risk) against their published forms and anchors."""

from __future__ import annotations

import math

import pytest

from oopdrake.injury.risk import (
    ais3_risks,
    chest_risk,
    hic15_risk,
    neck_force_risk,
    nij_risk,
)


def test_published_anchor_nij_one_is_22_percent():
    """Nij = 1 is 22 % AIS3+ on the NCAP curve (not the study's "30 % AIS3+", which is the
    AIS2+ figure)."""
    assert nij_risk(1.0) == pytest.approx(1 / (1 + math.exp(3.2269 - 1.9688)), rel=1e-12)
    assert round(nij_risk(1.0), 2) == 0.22


def test_each_curve_is_one_half_where_its_published_form_says():
    assert hic15_risk(math.exp(7.45231)) == pytest.approx(0.5, abs=1e-12)  # Φ(0)
    assert neck_force_risk(10.9745 / 2.375 * 1e3, "50th male") == pytest.approx(0.5)
    assert neck_force_risk(10.958 / 3.770 * 1e3, "5th female") == pytest.approx(0.5)
    d50 = (10.5456 / 1.568) ** (1 / 0.4612)  # mm: exponent term equals the intercept
    assert chest_risk(d50, "50th male") == pytest.approx(0.5)
    assert chest_risk(0.817 * d50, "5th female") == pytest.approx(0.5)  # the 0.817 scaling


def test_curves_rise_from_zero_and_stay_probabilities():
    assert hic15_risk(0.0) == 0.0
    for f in (hic15_risk, nij_risk, lambda x: neck_force_risk(1e3 * x, "5th female"),
              lambda x: chest_risk(10 * x, "50th male")):
        values = [f(x) for x in (0.1, 0.5, 1.0, 2.0, 5.0, 10.0)]
        assert all(0.0 <= v <= 1.0 for v in values)
        assert values == sorted(values) and values[-1] > values[0]


def test_joint_probability_and_what_is_extrapolated():
    criteria = {"hic15": 300.0, "nij": 0.5, "upper_neck_tension_n": 800.0,
                "upper_neck_compression_n": 200.0, "peak_rib_deflection_mm": 30.0,
                "thorax_deflection_mm": 12.0}
    risks = ais3_risks(criteria, "sid2s")
    head, neck, chest = (risks[f"risk_ais3_{r}"] for r in ("head", "neck", "chest"))
    assert chest == pytest.approx(chest_risk(30.0, "5th female"))  # her ribs, not the sternum
    assert neck == pytest.approx(max(nij_risk(0.5), neck_force_risk(800.0, "5th female")))
    assert risks["risk_ais3_joint"] == pytest.approx(1 - (1 - head) * (1 - neck) * (1 - chest))
    # the small-female neck curve is hers; no curve exists for her head (HIC's is the adult
    # male's) or her lateral ribs
    assert risks["risk_ais3_extrapolated"] == "head,chest"
    child = ais3_risks(criteria, "hiii_3yo")
    assert child["risk_ais3_extrapolated"] == "head,neck,chest"
    assert child["risk_ais3_chest"] == pytest.approx(chest_risk(12.0, "5th female"))


def test_missing_or_non_finite_criteria_are_left_out_and_unknown_dummy_is_refused():
    risks = ais3_risks({"hic15": float("nan"), "nij": 0.3}, "hiii_6yo")
    assert set(risks) == {"risk_ais3_neck", "risk_ais3_joint", "risk_ais3_extrapolated"}
    with pytest.raises(ValueError, match="unknown dummy"):
        ais3_risks({}, "hiii_10yo")
