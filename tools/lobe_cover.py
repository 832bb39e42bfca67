"""Where the side-wall lobes' push lands: on the pushed body, on another, or over nothing.

    python tools/lobe_cover.py SCENARIO [FIELD=VALUE ...] [--every-s 5e-4] [--json OUT]
    python tools/lobe_cover.py SCENARIO [FIELD=VALUE ...] --push-where-it-lies [--json OUT]

Runs one scenario and, every ``--every-s`` after the inflator fires, asks the spill where
the flat part of each body-limited lobe lies (:meth:`oopdrake.bag.spill.SideWallSpill.
flat_cover`). The model puts a lobe's whole push, pressure × flat part, on the body at its
edge point's foot; this tool reports, per pushed body, the push's impulse (N s) and the
shares of it whose flat part lies on that body, on any obstacle, or over nothing (beyond the
body's outline), so that the assumption can be judged run by run. A diagnostic: it does not
change the run.

``--push-where-it-lies`` is a sensitivity experiment instead: the run is made with each
lobe's push split over its flat part, each strip pushing the obstacle it lies on and the
strips past every outline pushing nothing
(:meth:`oopdrake.bag.spill.SideWallSpill.pushes_where_the_flat_lies`; not the work of the
lobes' volume, so not a model), and the tool prints the run's occupant metrics.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("overrides", nargs="*", metavar="FIELD=VALUE")
    parser.add_argument("--every-s", type=float, default=5e-4)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--push-where-it-lies", action="store_true",
                        help="run with the lobes' push where their flat parts lie (experiment)")
    args = parser.parse_args()

    from pydrake.multibody.tree import BodyIndex
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    from oopdrake.errors import UserError
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import advance_folded_then_fired, build_diagram

    try:
        scenario = load_scenario(args.scenario, args.overrides)
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.push_where_it_lies:
        return _experiment(scenario, args)
    built = build_diagram(scenario)
    spill = built.airbag.spill
    fire = scenario.airbag.fire_time_s
    impulse = defaultdict(float)
    same = defaultdict(float)
    anyb = defaultdict(float)
    peak = {"time_s": 0.0, "push_n": 0.0}
    last = [-1]

    def monitor(root):
        t = root.get_time()
        k = int(round((t - fire) / args.every_s))
        if t < fire or abs(t - fire - k * args.every_s) > 1e-9 or k == last[0]:
            return EventStatus.DidNothing()
        last[0] = k
        c = spill.flat_cover(spill.GetMyContextFromRoot(root))
        for b in np.unique(c["body"]):
            sel = c["body"] == b
            push = c["push_n"][sel]
            impulse[int(b)] += push.sum() * args.every_s
            same[int(b)] += (push * c["same_body_share"][sel]).sum() * args.every_s
            anyb[int(b)] += (push * c["any_obstacle_share"][sel]).sum() * args.every_s
        total = float(c["push_n"].sum())
        if total > peak["push_n"]:
            peak.update(time_s=t, push_n=total,
                        mean_flat_m=float(np.mean(c["flat_m"])) if total else 0.0,
                        on_body_share=float(c["push_n"] @ c["same_body_share"]) / total,
                        on_any_share=float(c["push_n"] @ c["any_obstacle_share"]) / total)
        return EventStatus.DidNothing()

    simulator = Simulator(built.diagram)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    advance_folded_then_fired(simulator, built.plant, built.bag, fire, scenario.duration_s)
    rows = []
    for b in sorted(impulse, key=lambda b: -impulse[b]):
        name = built.plant.get_body(BodyIndex(b)).name()
        j = impulse[b]
        rows.append({"body": name, "impulse_ns": j,
                     "on_body_share": same[b] / j if j else 0.0,
                     "on_other_share": (anyb[b] - same[b]) / j if j else 0.0,
                     "over_nothing_share": 1.0 - anyb[b] / j if j else 0.0})
    print(f"{args.scenario} {' '.join(args.overrides)}")
    print("| body | lobe impulse (N s) | flat on it | on another obstacle | over nothing |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['body']} | {r['impulse_ns']:.2f} | {100 * r['on_body_share']:.0f} % | "
              f"{100 * r['on_other_share']:.0f} % | {100 * r['over_nothing_share']:.0f} % |")
    if peak["push_n"]:
        print(f"Peak push {peak['push_n']:.0f} N at {1e3 * peak['time_s']:.1f} ms: mean flat part "
              f"{100 * peak['mean_flat_m']:.1f} cm, {100 * peak['on_body_share']:.0f} % of it on "
              f"the pushed body, {100 * peak['on_any_share']:.0f} % on any obstacle.")
    if args.json is not None:
        args.json.write_text(json.dumps({"bodies": rows, "peak": peak}, indent=1),
                             encoding="utf-8")
    return 0


#: Metrics the experiment prints (those present in the run).
EXPERIMENT_METRICS = ("peak_rib_deflection_mm", "rib_upper_deflection_mm",
                      "rib_middle_deflection_mm", "rib_lower_deflection_mm",
                      "thorax_deflection_mm", "thorax_deflection_rate_mps", "vc_mps",
                      "upper_neck_tension_n", "bag_peak_pressure_pa", "bag_impulse_thorax_ns")


def _experiment(scenario, args) -> int:
    """The run with the lobes' push where their flat parts lie; prints its metrics."""
    from oopdrake.bag.spill import SideWallSpill
    from oopdrake.simulate import run_scenario

    def where_it_lies(self, context, output) -> None:
        output.set_value(self.pushes_where_the_flat_lies(context))

    SideWallSpill._calc_lobe_forces = where_it_lies  # before the diagram binds the port
    result = run_scenario(scenario)
    shown = {k: result.metrics[k] for k in EXPERIMENT_METRICS if k in result.metrics}
    print(f"{args.scenario} {' '.join(args.overrides)} (push where the flat lies): "
          f"{result.status}")
    for k, v in shown.items():
        print(f"  {k}: {v:.4g}")
    if args.json is not None:
        args.json.write_text(json.dumps({"status": result.status, **result.metrics},
                                        default=str, indent=1), encoding="utf-8")
    return 0 if result.status == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
