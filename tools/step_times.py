"""Where a run's time goes: wall time per plant step and contact faces, window by window.

    python tools/step_times.py SCENARIO.yaml [FIELD=VALUE ...] [--windows-ms 0,10,20,...]

Steps the scenario's full diagram as a run does and prints, for the settle and for windows
after the fire time, the steps, their wall time, the mean wall time per step and the mean
number of hydroelastic contact faces (each face is one SAP constraint; Drake's step cost grows
with faces × the degrees of freedom of the trees they touch, DESIGN.md). The faces are counted
in a monitor whose own time is left out of the steps' times.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: Window edges after the fire time, ms (the last window runs to the end).
DEFAULT_WINDOWS_MS = (0, 10, 20, 30, 40, 50, 60, 80, 120)


def step_times(path: Path, overrides: list[str]) -> tuple[float, float, np.ndarray]:
    """(fire time s, end time s, rows of [time s, step wall s, faces]) of one run."""
    from pydrake.systems.framework import EventStatus

    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import (
        add_monitor,
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    scenario = load_scenario(path, overrides)
    built = build_diagram(scenario)
    simulator = new_simulator(built)
    plant = built.plant
    plant_context = plant.GetMyContextFromRoot(simulator.get_context())
    port = plant.get_contact_results_output_port()
    rows: list[tuple[float, float, int]] = []
    resumed = [time.perf_counter()]

    def monitor(context):
        stepped = time.perf_counter() - resumed[0]
        results = port.Eval(plant_context)
        faces = sum(results.hydroelastic_contact_info(k).contact_surface().num_faces()
                    for k in range(results.num_hydroelastic_contacts()))
        rows.append((context.get_time(), stepped, faces))
        resumed[0] = time.perf_counter()
        return EventStatus.Succeeded()

    add_monitor(simulator, monitor)
    simulator.Initialize()
    resumed[0] = time.perf_counter()
    advance_folded_then_fired(simulator, plant, built.bag, scenario.airbag.fire_time_s,
                              scenario.duration_s)
    return scenario.airbag.fire_time_s, scenario.duration_s, np.array(rows[1:])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("overrides", nargs="*", metavar="FIELD=VALUE")
    parser.add_argument("--windows-ms", default=",".join(map(str, DEFAULT_WINDOWS_MS)),
                        help="window edges after the fire time, ms (comma-separated)")
    args = parser.parse_args()
    edges_ms = [float(e) for e in args.windows_ms.split(",")]
    fire, end, rows = step_times(args.scenario, args.overrides)
    t, wall, faces = rows[:, 0], rows[:, 1], rows[:, 2]
    edges = [-np.inf, *(fire + 1e-3 * e for e in edges_ms), np.inf]
    print(f"{args.scenario} {' '.join(args.overrides)}: {len(t)} steps, {wall.sum():.1f} s "
          f"stepping (fire at {fire:g} s, end {end:g} s)")
    print("window after fire (ms)   steps   wall s  ms/step  faces (mean)  share")
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (t > lo + 1e-9) & (t <= hi + 1e-9)
        if not sel.any():
            continue
        name = ("settle" if lo == -np.inf else
                f"{1e3 * (lo - fire):.0f} to {1e3 * (min(hi, end) - fire):.0f}")
        print(f"{name:>22s} {sel.sum():7d} {wall[sel].sum():8.2f} {1e3 * wall[sel].mean():8.2f}"
              f" {faces[sel].mean():13.0f} {wall[sel].sum() / wall.sum():6.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
