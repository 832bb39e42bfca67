"""Settle once, branch every design point (oopdrake.simulate.settled): a run started from a
shared settle gives the numbers of a run of its own."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from oopdrake import simulate
from oopdrake.scenario import load_scenario

SID = "scenarios/twg_3_3_3_6_sid2s.yaml"
HEIDELBERG = "scenarios/heidelberg.yaml"
#: 4 ms past the fire time (0.1 s): the inflator is burning and the pack unfolding.
SHORT = ["duration_s=0.104"]


def test_the_settle_key_ignores_only_what_acts_from_the_fire_time():
    base = load_scenario(SID, SHORT)
    design = load_scenario(SID, SHORT + ["airbag.mass_flow_scale=9", "airbag.strap_length_m=0.5",
                                         "airbag.fabric_permeability=0.01"])
    assert simulate.settle_key(base) == simulate.settle_key(design)
    for other in (["airbag.fire_time_s=0.09"], ["occupant.pose.xyz_m=[0.22, 0.268, 0.433]"],
                  ["airbag.panel_rows=8"], ["plant.time_step=1e-4"]):
        assert simulate.settle_key(load_scenario(SID, SHORT + other)) != simulate.settle_key(base)


def test_a_design_point_branched_from_another_ones_settle_is_bit_identical_to_its_own_run():
    """Settle the study's weakest corner of the Heidelberg test (the 50th male on his seat,
    2 cm from the wall, 20 ms), branch its strongest from it: channels and metrics equal
    those of the strong corner run from t = 0 (NaN where both are NaN)."""
    simulate._SETTLED.clear()
    short = ["duration_s=0.034"]  # 14 ms past the fire time
    weak = load_scenario(HEIDELBERG, short + ["airbag.mass_flow_scale=1.4",
                                              "airbag.strap_length_m=0.5",
                                              "airbag.fabric_permeability=0.01"])
    strong = load_scenario(HEIDELBERG, short + ["airbag.mass_flow_scale=9",
                                                "airbag.strap_length_m=0.14",
                                                "airbag.fabric_permeability=0.0"])
    simulate.settled(weak)
    assert len(simulate._SETTLED) == 1
    branched = simulate.run_scenario(strong, share_settle=True)
    assert len(simulate._SETTLED) == 1  # the weak corner's settle was used
    full = simulate.run_scenario(strong)
    assert branched.status == full.status == "ok"
    pd.testing.assert_frame_equal(branched.channels, full.channels, check_exact=True)
    assert full.metrics["bag_peak_pressure_pa"] > 101.3e3 + 500.0  # the bag is filling
    assert full.metrics["bag_peak_load_thorax_n"] > 0.0  # and on his chest
    for key, value in full.metrics.items():
        if key == "wall_time_s":
            continue
        mine = branched.metrics[key]
        assert mine == value or (isinstance(value, float) and math.isnan(value)
                                 and math.isnan(mine)), key
    assert np.all(np.diff(branched.channels["time_s"].to_numpy()) > 0.0)
