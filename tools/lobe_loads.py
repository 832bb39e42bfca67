"""Where the side-wall lobes push the occupant and the interior, body by body.

    python tools/lobe_loads.py SCENARIO [FIELD=VALUE ...] [--every-s 5e-4] [--json OUT]

Runs one scenario and, every ``--every-s`` after the inflator fires, takes the lobes' loads
(:mod:`oopdrake.bag.lobe_section`: the surface pressure where a lobe lies on a body, the
flank where it rises past a body's outline) and sums, per body, their impulse along the
deployment axis and across it (N s), the flanks' share, and the peak of the lobes' total
push. A diagnostic: it does not change the run.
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
    args = parser.parse_args()

    from pydrake.multibody.tree import BodyIndex
    from pydrake.systems.framework import EventStatus

    from oopdrake.errors import UserError
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import (
        add_monitor,
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    try:
        scenario = load_scenario(args.scenario, args.overrides)
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    built = build_diagram(scenario)
    spill = built.airbag.spill
    geometry = spill.geometry
    axis = spill._axis
    fire = scenario.airbag.fire_time_s
    sums = defaultdict(lambda: np.zeros(3))  # axial, across, flanks' (N s)
    peak = {"time_s": 0.0, "push_n": 0.0}
    last = [-1]

    def monitor(root):
        t = root.get_time()
        k = int(round((t - fire) / args.every_s))
        if t < fire or abs(t - fire - k * args.every_s) > 1e-9 or k == last[0]:
            return EventStatus.DidNothing()
        last[0] = k
        context = spill.GetMyContextFromRoot(root)
        held, sec = spill._sections.Eval(context)
        gauge = float(spill.GetInputPort("pressure_pa").Eval(context)[0]) - spill._p_amb
        if sec is None or gauge <= 0.0 or len(sec.load_body) == 0:
            return EventStatus.DidNothing()
        x = context.get_discrete_state(0).get_value()
        q = spill.GetInputPort("panel_state").Eval(context)[: geometry.n_panels]
        coef = geometry.point_coefficients_m(x, q)[held][sec.load_point]
        force = (gauge * coef)[:, None] * sec.load_W
        along = force @ axis
        across = np.linalg.norm(force - along[:, None] * axis[None, :], axis=1)
        for b in np.unique(sec.load_body):
            sel = sec.load_body == b
            sums[int(b)] += args.every_s * np.array([
                along[sel].sum(), across[sel].sum(),
                np.linalg.norm(force[sel & sec.load_flank], axis=1).sum()])
        total = float(along.sum())
        if total > peak["push_n"]:
            peak.update(time_s=t - fire, push_n=total)
        return EventStatus.Succeeded()

    simulator = new_simulator(built)
    add_monitor(simulator, monitor)
    simulator.Initialize()
    advance_folded_then_fired(simulator, built.plant, built.bag, fire, scenario.duration_s)
    plant = built.plant
    rows = sorted(({"body": plant.get_body(BodyIndex(b)).name(), "axial_ns": float(v[0]),
                    "across_ns": float(v[1]), "flanks_ns": float(v[2])}
                   for b, v in sums.items()), key=lambda r: -r["axial_ns"])
    print(f"{'body':<24} {'axial N s':>10} {'across N s':>11} {'flanks N s':>11}")
    for r in rows:
        print(f"{r['body']:<24} {r['axial_ns']:>10.3f} {r['across_ns']:>11.3f} "
              f"{r['flanks_ns']:>11.3f}")
    print(f"peak axial push {peak['push_n']:.0f} N at {1e3 * peak['time_s']:.1f} ms after firing")
    if args.json:
        args.json.write_text(json.dumps({"bodies": rows, "peak": peak}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
