"""Speed of oopdrake: real-time factors, the default path against the reference, Python
overhead, parallel speed-up, memory.

    python tools/benchmark.py [--json] [--quick] [--skip-study]

Prints (or, with --json, one JSON object with these keys):

* ``speedup_vs_reference``: the reference path (``REFERENCE``: each run settles for itself,
  a 5e-5 s step, the whole duration) over the default path (settle shared, the scenario's own
  settings) on two design points of one configuration in one process, measured side by side in
  this run; ``reference_max_rel_change`` is the largest relative change of a metric between
  the two (0 while the default path is exact).
* ``real_time_factor``: {scenario: simulated seconds / wall seconds}, one process, whole run
  (build, simulate, criteria).
* ``overhead_ratio``: wall time of the full diagram divided by the same plant (same bodies,
  contact geometry, time step and step count) stepped without our Python systems (gas,
  geometry, spill, membrane load, end stops, sensors) and the loggers; it is fed, step by
  step, what those systems gave the full run's plant (the panels' actuation, and the lobes'
  push and the end stops as one generalized force), so it retraces the full run
  (``replay_max_position_diff`` in ``overhead_detail_s``: the largest gap of a generalized
  position at the end).
* ``speedup_2_workers``, ``study_wall_s``: a DoE batch with 1 and 2 workers (the 24-run study,
  scenarios/paper_doe.yaml; skipped with --skip-study).
* ``peak_rss_mb``: largest resident set of a worker process (MB).

``--quick`` (under 5 minutes) computes the same keys on a subset: the Heidelberg 2 cm case cut
25 ms after firing (the chest's peak, ``QUICK_CUT``) for the real-time factor, the reference
and the overhead, and a 2-run batch of it (A low and high) for the workers.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The quick workload's cut: the Heidelberg case to 25 ms after firing, s.
QUICK_CUT = ("duration_s=0.045",)
#: name → (scenario file, overrides).
SCENARIOS = {
    "twg_3_3_3_2_hiii3yo": ("scenarios/twg_3_3_3_2_hiii3yo.yaml", ()),
    "twg_3_3_3_5_hiii6yo": ("scenarios/twg_3_3_3_5_hiii6yo.yaml", ()),
    "twg_3_3_3_6_sid2s": ("scenarios/twg_3_3_3_6_sid2s.yaml", ()),
    "heidelberg_2cm": ("scenarios/heidelberg.yaml", ()),
    "heidelberg_2cm_25ms": ("scenarios/heidelberg.yaml", QUICK_CUT),
}
#: The reference path: today's settings at the time the benchmark was written (issue 17), each
#: run settling for itself. The default path may change; this one does not.
REFERENCE = ("plant.time_step=5e-05",)
#: Two design points of one configuration (the study's low-A long-strap and high-A short-strap
#: corners).
POINTS = (("airbag.mass_flow_scale=1.4", "airbag.strap_length_m=0.5"),
          ("airbag.mass_flow_scale=9", "airbag.strap_length_m=0.14"))
#: The workloads of a full and a quick benchmark.
FULL = {"real_time_factor": tuple(SCENARIOS), "reference": "twg_3_3_3_6_sid2s",
        "overhead": "twg_3_3_3_6_sid2s", "study": "scenarios/paper_doe.yaml"}
QUICK = {"real_time_factor": ("heidelberg_2cm_25ms",), "reference": "heidelberg_2cm_25ms",
         "overhead": "heidelberg_2cm_25ms", "study": None}
QUICK_DESIGN = """# tools/benchmark.py --quick: 2 runs of the Heidelberg 2 cm case, cut short.
design: full_factorial
seed: 1
factors:
  A: {field: airbag.mass_flow_scale, low: 1.4, high: 9.0}
configurations: [%s]
overrides: [%s]
"""


def real_time_factors(names) -> dict[str, float]:
    """Simulated seconds per wall second of each scenario (whole run, default path)."""
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import run_scenario

    out = {}
    for name in names:
        path, overrides = SCENARIOS[name]
        scenario = load_scenario(ROOT / path, overrides)
        result = run_scenario(scenario)
        out[name] = scenario.duration_s / result.metrics["wall_time_s"]
    return out


def speedup_vs_reference(config: str) -> dict[str, float]:
    """The two design points of ``POINTS`` on the reference path, then on the default path
    (the first settles, the second branches from it): wall seconds, their ratio and the
    largest relative change of a metric between the paths."""
    from oopdrake import simulate
    from oopdrake.scenario import load_scenario

    path, cut = SCENARIOS[config]
    path = ROOT / path
    simulate._SETTLED.clear()
    start = time.perf_counter()
    reference = [simulate.run_scenario(load_scenario(path, [*cut, *REFERENCE, *point])).metrics
                 for point in POINTS]
    reference_s = time.perf_counter() - start
    start = time.perf_counter()
    default = [simulate.run_scenario(load_scenario(path, [*cut, *point]),
                                     share_settle=True).metrics for point in POINTS]
    default_s = time.perf_counter() - start
    change = 0.0
    for ref, new in zip(reference, default, strict=True):
        for key, value in ref.items():
            other = new.get(key)
            if key == "wall_time_s" or not isinstance(value, float) or not isinstance(
                    other, float) or not (math.isfinite(value) and math.isfinite(other)):
                continue
            if value != other:
                change = max(change, abs(other - value) / max(abs(value), 1e-12))
    return {"reference_s": reference_s, "default_s": default_s,
            "speedup": reference_s / default_s, "max_rel_change": change}


def _record_plant_inputs(scenario):
    """Run ``scenario``'s full diagram once, untimed, and keep what its own systems fed the plant
    before every step: the panel actuation (the membrane load) and the generalized force of
    everything else (the side-wall lobes' push on the occupant, J^T·F, plus the joint end
    stops). Returns the sample times, both arrays (one row per sample) and the final
    generalized positions."""
    import numpy as np
    from pydrake.multibody.tree import MultibodyForces
    from pydrake.systems.framework import EventStatus

    from oopdrake.simulate import (
        add_monitor,
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    built = build_diagram(scenario)
    plant, bag = built.plant, built.bag
    simulator = new_simulator(built)
    spatial = plant.get_applied_spatial_force_input_port()
    generalized = plant.get_applied_generalized_force_input_port()
    actuation = plant.get_actuation_input_port(bag.model_instance)
    world = plant.world_frame()
    samples: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def record(root_context):
        context = plant.GetMyContextFromRoot(root_context)
        forces = MultibodyForces(plant)
        if generalized.HasValue(context):
            forces.mutable_generalized_forces()[:] = generalized.Eval(context)
        if spatial.HasValue(context):
            for force in spatial.Eval(context):
                body = plant.get_body(force.body_index)
                R_WB = plant.EvalBodyPoseInWorld(context, body).rotation()
                body.AddInForce(context, R_WB @ force.p_BoBq_B, force.F_Bq_W, world, forces)
        samples[root_context.get_time()] = (actuation.Eval(context).copy(),
                                            plant.CalcGeneralizedForces(context, forces))
        return EventStatus.Succeeded()

    add_monitor(simulator, record)
    simulator.Initialize()
    advance_folded_then_fired(simulator, plant, bag, scenario.airbag.fire_time_s,
                              scenario.duration_s)
    times = np.array(sorted(samples))
    q_end = plant.GetPositions(plant.GetMyContextFromRoot(simulator.get_context()))
    return (times, np.array([samples[t][0] for t in times]),
            np.array([samples[t][1] for t in times]), q_end)


def overhead_ratio(config: str) -> dict[str, float]:
    """Full diagram of ``config`` vs the bare plant with the same bodies, contact and loading.

    The bare plant (with its scene graph) gets, step by step, what the full run's systems fed
    it (:func:`_record_plant_inputs`): the panels' actuation and the generalized force of the
    lobes and the end stops, as zero-order-hold trajectories (C++ TrajectorySources). So it
    takes the same steps through the same contacts, without the Python gas, geometry,
    membrane-load, spill, end-stop and sensor systems and the loggers.
    ``replay_max_position_diff`` is the largest difference of a generalized position at the
    end between the two (m or rad; round-off of J^T·F against the plant's own sum).
    """
    import numpy as np
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import (
        add_models,
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    # The recording run first: it also pays the first-call costs (numba's cache, imports) that
    # neither timed run should.
    path, overrides = SCENARIOS[config]
    scenario = load_scenario(ROOT / path, overrides)
    times, actuation, generalized, q_full = _record_plant_inputs(scenario)
    built = build_diagram(scenario)
    simulator = new_simulator(built)
    simulator.Initialize()
    fire, end = scenario.airbag.fire_time_s, scenario.duration_s
    start = time.perf_counter()
    advance_folded_then_fired(simulator, built.plant, built.bag, fire, end)
    full = time.perf_counter() - start

    builder = DiagramBuilder()
    models = add_models(builder, scenario)
    plant, bag = models.plant, models.bag
    breaks = np.append(times, times[-1] + 1.0)

    def source(values: np.ndarray):
        """A held trajectory of one row per sample (held past the last)."""
        columns = values.T
        return builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
            breaks, np.hstack([columns, columns[:, -1:]]))))

    builder.Connect(source(actuation).get_output_port(),
                    plant.get_actuation_input_port(bag.model_instance))
    builder.Connect(source(generalized).get_output_port(),
                    plant.get_applied_generalized_force_input_port())
    bare_sim = Simulator(builder.Build())
    if bag.tension_constraints is not None:  # idle, as in the full run at this step
        bag.tension_constraints.set_active(
            plant, plant.GetMyMutableContextFromRoot(bare_sim.get_mutable_context()), False)
    bare_sim.Initialize()
    start = time.perf_counter()
    advance_folded_then_fired(bare_sim, plant, bag, fire, end)
    bare = time.perf_counter() - start
    q_bare = plant.GetPositions(plant.GetMyContextFromRoot(bare_sim.get_context()))
    return {"full_s": full, "bare_plant_s": bare, "ratio": full / bare,
            "replay_max_position_diff": float(np.max(np.abs(q_bare - q_full)))}


def study_speedup(design: str | None) -> dict[str, float]:
    """Wall time of a batch with 1 and 2 workers (``design``, or the quick 2-run Heidelberg
    batch); largest worker RSS."""
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            if design is None:
                path = Path(tmp) / "quick_doe.yaml"
                scenario, cut = SCENARIOS["heidelberg_2cm_25ms"]
                path.write_text(QUICK_DESIGN % (ROOT / scenario, ", ".join(cut)),
                                encoding="utf-8")
            else:
                path = ROOT / design
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "oopdrake.cli", "doe",
                            str(path), "--out", f"{tmp}/study",
                            "--workers", str(workers), "--no-report", "--quiet"],
                           check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
            times[workers] = time.perf_counter() - start
    rss_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return {"wall_1_worker_s": times[1], "wall_2_workers_s": times[2],
            "speedup": times[1] / times[2], "peak_rss_mb": rss_mb}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true",
                        help="the same keys on a subset (a few minutes)")
    parser.add_argument("--skip-study", action="store_true", help="skip the 1- and 2-worker batch")
    args = parser.parse_args()
    work = QUICK if args.quick else FULL
    result: dict = {"mode": "quick" if args.quick else "full"}
    reference = speedup_vs_reference(work["reference"])
    result["speedup_vs_reference"] = reference["speedup"]
    result["reference_max_rel_change"] = reference["max_rel_change"]
    result["reference_detail_s"] = {"config": work["reference"],
                                    "reference_s": reference["reference_s"],
                                    "default_s": reference["default_s"]}
    result["real_time_factor"] = real_time_factors(work["real_time_factor"])
    overhead = overhead_ratio(work["overhead"])
    result["overhead_ratio"] = overhead["ratio"]
    result["overhead_detail_s"] = {"config": work["overhead"],
                                   **{k: v for k, v in overhead.items() if k != "ratio"}}
    if not args.skip_study:
        study = study_speedup(work["study"])
        result["speedup_2_workers"] = study["speedup"]
        result["study_wall_s"] = {"design": work["study"] or "quick 2-run Heidelberg",
                                  "1": study["wall_1_worker_s"], "2": study["wall_2_workers_s"]}
        result["peak_rss_mb"] = study["peak_rss_mb"]
    else:
        result["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            print(f"{key}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
