"""The bag's metrics from a run's channels: pressure, deployment times, in-place share, balances."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from oopdrake.bag.layout import FULL_VOLUME_FRACTION, BagLayout
from oopdrake.bag.membrane import BagGeometry, MembraneLoad
from oopdrake.gas.model import I_MIN, GasModel


def bag_metrics(channels: pd.DataFrame, layout: BagLayout, model: GasModel, load: MembraneLoad,
                gas_state_0: np.ndarray, gas_state: np.ndarray,
                fire_time_s: float) -> dict[str, float]:
    """Bag metrics: peak pressure, deployment times (from firing), balances.

    ``bag_time_to_full_s``: first time the volume reaches 95 % of the full (straps taut)
    volume, NaN if it never does (an occupant in the way). ``bag_time_to_deployed_s``: first
    time the volume reaches 95 % of the largest volume of the run (the end of the deployment,
    also when obstructed: then it includes the time the bag spends pushing the occupant away).
    ``bag_time_to_unfolded_s``: first time every panel is unfolded (at 95 % of its strap
    length, or stopped by contact). ``bag_time_in_place_s``: first time 95 % of the panels have
    been out (95 % of their strap length) or on something (see :func:`in_place_fraction`),
    NaN if the bag never gets there; ``bag_in_place_fraction_35ms``: the share of panels in
    place ``IN_PLACE_BY_S`` after firing; ``bag_volume_fraction_35ms``: the bag's volume then
    over its full volume (a continuous measure of how far out a free bag is, which a response
    surface can fit where the in-place share jumps from 0 to 1). All are measured from the
    fire time; the two at 35 ms are NaN for a run that ends sooner.
    ``bag_face_tension_capped_s``: time for which the face's Laplace tension was held at the
    plant step's stability cap (0 when the step resolves the tension throughout).
    """
    full = layout.full_volume_m3
    t = channels["time_s"].to_numpy()
    v = channels["bag_volume_m3"].to_numpy()
    p = channels["bag_pressure_pa"].to_numpy()
    reached = np.nonzero(v >= FULL_VOLUME_FRACTION * full)[0]
    deployed = np.nonzero(v >= FULL_VOLUME_FRACTION * np.max(v))[0]
    unfolded = np.nonzero(channels["bag_unfolded_fraction"].to_numpy() >= 1.0)[0]
    in_place = in_place_fraction(channels, layout, fire_time_s)
    placed = np.nonzero(in_place >= FULL_VOLUME_FRACTION)[0]
    by = np.nonzero(t - fire_time_s <= IN_PLACE_BY_S + 1e-12)[0]
    long_enough = t[-1] - fire_time_s >= IN_PLACE_BY_S - 1e-12
    return {
        "bag_peak_pressure_pa": float(np.max(p)),
        "bag_peak_pressure_time_s": float(t[int(np.argmax(p))] - fire_time_s),
        "bag_time_to_full_s": float(t[reached[0]] - fire_time_s) if reached.size else math.nan,
        "bag_time_to_deployed_s": float(t[deployed[0]] - fire_time_s),
        "bag_time_to_unfolded_s": (float(t[unfolded[0]] - fire_time_s) if unfolded.size
                                   else math.nan),
        "bag_time_in_place_s": (float(t[placed[0]] - fire_time_s) if placed.size
                                else math.nan),
        "bag_in_place_fraction_35ms": float(in_place[by[-1]]) if long_enough else math.nan,
        "bag_volume_fraction_35ms": float(v[by[-1]] / full) if long_enough else math.nan,
        "bag_face_tension_capped_s": tension_capped_s(load, t, p),
        "bag_full_volume_m3": float(full),
        "bag_peak_volume_m3": float(np.max(v)),
        "bag_peak_spill_volume_m3": float(channels["bag_spill_volume_m3"].max()),
        "bag_max_blocked_area_m2": float(channels["bag_blocked_area_m2"].max()),
        "bag_inflator_mass_kg": float(gas_state[I_MIN] - gas_state_0[I_MIN]),
        "bag_mass_balance_rel_error": float(model.mass_balance_error(gas_state_0, gas_state)),
        "bag_energy_balance_rel_error": float(model.energy_balance_error(gas_state_0, gas_state)),
    }


#: The study's latest full deployment in the vehicle, s after firing (STUDY.md §3: 20–35 ms).
IN_PLACE_BY_S = 0.035


def in_place_fraction(channels: pd.DataFrame, layout: BagLayout,
                      fire_time_s: float) -> np.ndarray:
    """Share of panels in place at each sample (0 … 1, never falling).

    A panel is in place once, since firing, it has reached 95 % of its strap length (out) or
    touched something (on the occupant, the seat, the door): a bag in place has nothing left
    to unfold. Unlike the volume-based deployment time, a weak bag that stalls part-way out
    never gets there. A bag counts as in place at 95 % of its panels (as it counts as full at
    95 % of its volume): a panel between two contacts, held back by the face's tension, may
    never be out or touching (the nominal Heidelberg bag: one edge panel of 130 stays at 77 %
    of its strap beside the chest).
    """
    n = layout.n_panels
    q = channels[[f"panel_{i}_travel_m" for i in range(n)]].to_numpy()
    blocked = channels[[f"panel_{i}_blocked_m2" for i in range(n)]].to_numpy()
    fired = (channels["time_s"].to_numpy() >= fire_time_s)[:, None]
    placed = fired & ((q >= BagGeometry.UNFOLDED_TRAVEL_FRACTION * layout.strap_length_m)
                      | (blocked > 0.0))
    return np.mean(np.logical_or.accumulate(placed, axis=0), axis=1)


def tension_capped_s(load: MembraneLoad, t_s: np.ndarray, p_pa: np.ndarray) -> float:
    """Time, s, for which the face tension of the pressure log exceeded the stability cap."""
    if len(t_s) < 2:
        return 0.0
    capped = load.face_tension_n_per_m(p_pa) > load.max_face_tension_n_per_m
    return float(np.sum(np.diff(t_s)[capped[1:]]))
