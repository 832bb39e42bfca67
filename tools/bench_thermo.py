"""Microbenchmark of the gas thermodynamics' scalar calls (prints timings, no assertions).

Run: ``python tools/bench_thermo.py`` (with the package installed, or ``PYTHONPATH=.``).
The gas model calls these once per RK4 stage of every gas substep, so a run of 0.2 s at
5e-5 s makes ~10⁵ of each: at ~0.2 µs a call they cost milliseconds, at 20 µs seconds.
"""

from __future__ import annotations

import argparse
import time

from oopdrake.gas.thermo import INFLATOR_GAS


def per_call_us(fn, value: float, calls: int) -> float:
    """Mean wall time of one scalar call, µs (best of three batches)."""
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(calls):
            fn(value)
        best = min(best, (time.perf_counter() - start) / calls)
    return 1e6 * best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20_000)
    args = parser.parse_args()
    for name in ("cp", "cv", "gamma", "h", "u"):
        us = per_call_us(getattr(INFLATOR_GAS, name), 612.3, args.calls)
        print(f"INFLATOR_GAS.{name}(612.3 K): {us:.3f} µs per scalar call")


if __name__ == "__main__":
    main()
