"""Turn an inflator tank test into a mass-flow curve, and place it on the study's factor A.

    python tools/tank_test.py TRACE.csv [--out MDOT.csv] [--tank-volume-m3 0.0283]
        [--inflow-temperature-k 728] [--isothermal]

TRACE.csv has a ``time_s`` column and an absolute ``pressure_pa`` column (the closed-tank
pressure after the inflator fires). The inversion (``oopdrake.gas.inflator.invert_tank_test``)
integrates the tank's mass and energy balance with the study's inflator gas (docs/study.md §2)
and differentiates the inflator gas mass. Writes ``time_s, mdot_kg_per_s`` (default: beside the
trace, ``*_mdot.csv``) and prints the total gas mass, the peak flow and the scale on the
reference curve (factor A) that gives the same total mass. Bad input: one line, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from oopdrake.atomic import write_text_atomic
from oopdrake.errors import UserError
from oopdrake.gas.inflator import (
    INFLATOR_GAS,
    INFLATOR_TEMPERATURE_K,
    invert_tank_test,
    reference_curve,
)

#: The common 1 ft³ inflator test tank, m³.
DEFAULT_TANK_M3 = 0.0283


def read_trace(path: Path) -> tuple[pd.Series, pd.Series]:
    """The ``time_s`` and ``pressure_pa`` columns of a tank-test CSV."""
    if not path.is_file():
        raise UserError(f"{path}: no such file")
    try:
        table = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: not a CSV table ({exc.__class__.__name__})") from None
    missing = [c for c in ("time_s", "pressure_pa") if c not in table.columns]
    if missing:
        raise UserError(f"{path}: missing column(s) {', '.join(missing)}; the trace needs "
                        "time_s (s) and pressure_pa (absolute Pa)")
    return table["time_s"], table["pressure_pa"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trace", type=Path)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--tank-volume-m3", type=float, default=DEFAULT_TANK_M3)
    parser.add_argument("--inflow-temperature-k", type=float, default=INFLATOR_TEMPERATURE_K)
    parser.add_argument("--isothermal", action="store_true",
                        help="isothermal tank (default: adiabatic energy balance)")
    args = parser.parse_args(argv)
    try:
        t, p = read_trace(args.trace)
        try:
            result = invert_tank_test(t.to_numpy(), p.to_numpy(), args.tank_volume_m3,
                                      INFLATOR_GAS, args.inflow_temperature_k,
                                      adiabatic=not args.isothermal)
        except UserError as exc:
            raise UserError(f"{args.trace}: {exc}") from None
        out = args.out or args.trace.with_name(f"{args.trace.stem}_mdot.csv")
        table = pd.DataFrame({"time_s": result.curve.times_s,
                              "mdot_kg_per_s": result.curve.mdot_kg_per_s})
        write_text_atomic(out, table.to_csv(index=False))
    except UserError as exc:
        print(f"tank_test.py: error: {exc}", file=sys.stderr)
        return 2
    total = result.curve.total_mass()
    print(f"inflator gas {1e3 * total:.3f} g, peak {result.curve.peak_kg_per_s:.4f} kg/s; "
          f"factor A with the same gas mass: {total / reference_curve().total_mass():.3g} "
          f"(study range 1.4-9.0); wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
