"""Calibrate the reference inflator curve to the study's free bag (docs/study.md §3).

Searches the peak and rise time of the reference curve shape (rise exponent, plateau and burn
end fixed; the decay is the rest of the burn) so that the nominal free deployment (A = 5.2,
B = 0.18 m, C = 0.005) is full (95 % of 3.44 L) at 20 ms and peaks at 168 kPa absolute. The
burn end is the study's third number: in the vehicle the bag is deployed by 20–35 ms, which a
bag held back by an occupant only is once the gas stops (check with the TWG scenarios, whose
test asserts the window). Prints the constants to put in ``oopdrake/gas/inflator.py``.

    python tools/calibrate_free_bag.py [--burn-ms 26] [--hold-ms 0] [--exponent 3]

(the defaults are the constants in ``inflator.py``)
"""

from __future__ import annotations

import argparse
from unittest import mock

from scipy.optimize import least_squares

from oopdrake.gas import inflator
from oopdrake.scenario import load_scenario
from oopdrake.simulate import run_scenario

TARGET_FULL_S = 0.020
TARGET_PEAK_PA = 168e3


def free_bag(peak_kg_per_s: float, rise_s: float, hold_s: float, decay_s: float,
             exponent: float):
    """(time to full s, peak pressure Pa) of the nominal free deployment with this A=1 curve."""
    curve = inflator.reference_curve_shape(peak_kg_per_s, rise_s, hold_s, decay_s,
                                           inflator.REFERENCE_N_POINTS, exponent)
    scenario = load_scenario("scenarios/free_deployment.yaml")
    with mock.patch("oopdrake.simulate.reference_curve", lambda: curve):
        m = run_scenario(scenario).metrics
    return m["bag_time_to_full_s"], m["bag_peak_pressure_pa"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--burn-ms", type=float, default=inflator.REFERENCE_BURN_S * 1e3)
    parser.add_argument("--hold-ms", type=float, default=inflator.REFERENCE_HOLD_S * 1e3)
    parser.add_argument("--exponent", type=float, default=inflator.REFERENCE_RISE_EXPONENT)
    args = parser.parse_args()
    burn, hold, exponent = args.burn_ms * 1e-3, args.hold_ms * 1e-3, args.exponent
    longest_rise = burn - hold - 1e-3  # leave at least 1 ms of decay

    def residual(z):
        full, peak = free_bag(z[0], z[1], hold, burn - hold - z[1], exponent)
        full = full if full == full else 0.1  # NaN: never full
        r = [(full - TARGET_FULL_S) / 0.5e-3, (peak - TARGET_PEAK_PA) / 2e3]
        print(f"peak {z[0]:.5f} kg/s rise {z[1] * 1e3:.3f} ms -> full {full * 1e3:.2f} ms, "
              f"p {peak / 1e3:.1f} kPa", flush=True)
        return r

    z0 = [inflator.REFERENCE_PEAK_KG_PER_S, min(inflator.REFERENCE_RISE_S, longest_rise)]
    sol = least_squares(residual, z0, x_scale=[0.01, 0.005], diff_step=[0.02, 0.02],
                        bounds=([1e-3, 1e-3], [1.0, longest_rise]))
    print(f"REFERENCE_PEAK_KG_PER_S = {sol.x[0]:.5f}\nREFERENCE_RISE_S = {sol.x[1]:.5f}\n"
          f"(decay {(burn - hold - sol.x[1]) * 1e3:.2f} ms)")


if __name__ == "__main__":
    main()
