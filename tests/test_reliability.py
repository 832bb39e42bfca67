"""Determinism and extreme-but-legal designs (issue 7 reliability)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oopdrake.scenario import load_scenario
from oopdrake.simulate import run_scenario


def _metrics(result) -> dict:
    return {k: v for k, v in result.metrics.items() if not k.startswith("wall_")}


def test_same_inputs_give_the_same_numbers():
    """Two runs of one scenario (with a dummy) are identical, channel by channel."""
    overrides = ["duration_s=0.12"]
    a = run_scenario(load_scenario("scenarios/twg_3_3_3_6_sid2s.yaml", overrides))
    b = run_scenario(load_scenario("scenarios/twg_3_3_3_6_sid2s.yaml", overrides))
    assert a.status == b.status == "ok"
    assert _metrics(a) == _metrics(b)
    assert np.array_equal(a.channels.to_numpy(), b.channels.to_numpy())


EXTREMES = [
    ("free_deployment", ["airbag.mass_flow_scale=20", "airbag.fabric_permeability=0.05",
                         "airbag.strap_length_m=0.05"]),
    ("free_deployment", ["airbag.mass_flow_scale=20", "airbag.fabric_permeability=0",
                         "airbag.strap_length_m=0.8"]),
    ("free_deployment", ["airbag.mass_flow_scale=1.4", "airbag.fabric_permeability=0.05",
                         "airbag.strap_length_m=0.8"]),
    ("twg_3_3_3_2_hiii3yo", ["airbag.mass_flow_scale=20", "airbag.strap_length_m=0.8",
                             "airbag.fabric_permeability=0", "duration_s=0.14"]),
    ("twg_3_3_3_5_hiii6yo", ["airbag.mass_flow_scale=20", "airbag.strap_length_m=0.05",
                             "airbag.fabric_permeability=0.05", "duration_s=0.14"]),
    ("twg_3_3_3_6_sid2s", ["airbag.mass_flow_scale=20", "airbag.strap_length_m=0.8",
                           "airbag.fabric_permeability=0", "duration_s=0.14"]),
    ("heidelberg", ["airbag.mass_flow_scale=20", "airbag.strap_length_m=0.05",
                    "airbag.fabric_permeability=0.05", "duration_s=0.06"]),
]


@pytest.mark.parametrize(("name", "overrides"), EXTREMES,
                         ids=[f"{n}-{i}" for i, (n, _) in enumerate(EXTREMES)])
def test_extreme_designs_finish_and_stay_physical(name, overrides):
    """Every extreme here is a legal design (inflator ×20 or ×1.4, straps 5 or 80 cm, fabric
    sealed or 5× the study's most permeable): each must finish, with a physical gas and
    conserved mass and energy. Only the times a bag never reaches may be NaN."""
    result = run_scenario(load_scenario(f"scenarios/{name}.yaml", overrides))
    assert result.status == "ok", result.reason
    ch = result.channels
    assert np.isfinite(ch.to_numpy()).all()
    assert (ch["bag_pressure_pa"] > 0.0).all()
    assert (ch["bag_temperature_k"] > 0.0).all()
    assert (ch["bag_volume_m3"] > 0.0).all()
    assert result.metrics["bag_mass_balance_rel_error"] < 1e-6
    # 1e-9 at the nominal design, 6e-6 at worst here (A = 20, η = 0.05, 5 cm straps). A bag
    # that leaks faster than it fills (A = 1.4, η = 0.05) chatters around ambient; before the
    # gas step split the steps in which its outflow switches on, it kept 1e-3.
    assert result.metrics["bag_energy_balance_rel_error"] < 1e-5
    may_be_nan = {"bag_time_to_full_s", "bag_time_to_unfolded_s", "bag_time_in_place_s"}
    for key, value in result.metrics.items():
        if isinstance(value, float) and key not in may_be_nan:
            assert math.isfinite(value), key
