"""Speed of oopdrake: real-time factors, Python overhead, parallel speed-up, memory.

    python tools/benchmark.py [--json] [--skip-study]

Prints (or, with --json, one JSON object with these keys):

* ``real_time_factor``: {scenario: simulated seconds / wall seconds} for the three TWG
  scenarios and the Heidelberg 2 cm case, one process, whole run (build, simulate, criteria).
* ``overhead_ratio``: wall time of the full TWG SID-IIs diagram divided by the same plant (same
  bodies, contact geometry, time step and step count) stepped without the gas, geometry,
  membrane-load, sensor and logger systems; the panels get the full run's panel forces as a
  generalized-force trajectory, so the bag deploys and touches the dummy the same way.
  Measured side by side in this process.
* ``settle_sharing_speedup``: two SID-IIs design points run each from t = 0, over the same two
  with the second started from the first one's settle (the batches' default).
* ``speedup_2_workers``: the 24-run study (scenarios/paper_doe.yaml) with 1 worker divided by 2
  workers, same machine, same run (skipped with --skip-study).
* ``peak_rss_mb``: largest resident set of a worker process (MB).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {
    "twg_3_3_3_2_hiii3yo": ("scenarios/twg_3_3_3_2_hiii3yo.yaml", []),
    "twg_3_3_3_5_hiii6yo": ("scenarios/twg_3_3_3_5_hiii6yo.yaml", []),
    "twg_3_3_3_6_sid2s": ("scenarios/twg_3_3_3_6_sid2s.yaml", []),
    "heidelberg_2cm": ("scenarios/heidelberg.yaml", []),
}


def real_time_factors() -> dict[str, float]:
    """Simulated seconds per wall second of each scenario (whole run)."""
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import run_scenario

    out = {}
    for name, (path, overrides) in SCENARIOS.items():
        scenario = load_scenario(ROOT / path, overrides)
        result = run_scenario(scenario)
        out[name] = scenario.duration_s / result.metrics["wall_time_s"]
    return out


def overhead_ratio() -> dict[str, float]:
    """Full SID-IIs diagram vs the bare plant with the same bodies, contact and loading.

    The bare plant gets the panel forces of the full run (pressure × area + straps,
    recomputed from its logged channels) as a zero-order-hold generalized-force trajectory
    (a C++ TrajectorySource): the same deployment and contact, without the Python gas,
    geometry, membrane-load and sensor systems and the loggers.
    """
    import numpy as np
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from oopdrake.bag.membrane import MembraneLoad
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import (
        add_models,
        advance_folded_then_fired,
        build_diagram,
        collect_channels,
    )

    scenario = load_scenario(ROOT / "scenarios/twg_3_3_3_6_sid2s.yaml")
    built = build_diagram(scenario)
    simulator = Simulator(built.diagram)
    simulator.Initialize()
    fire, end = scenario.airbag.fire_time_s, scenario.duration_s
    start = time.perf_counter()
    advance_folded_then_fired(simulator, built.plant, built.bag, fire, end)
    full = time.perf_counter() - start
    channels = collect_channels(built, simulator.get_context())
    load = built.diagram.GetSubsystemByName("membrane_load")
    assert isinstance(load, MembraneLoad)
    n = built.bag.layout.n_panels
    q = channels[[f"panel_{i}_travel_m" for i in range(n)]].to_numpy()
    v = channels[[f"panel_{i}_velocity_mps" for i in range(n)]].to_numpy()
    p = channels["bag_pressure_pa"].to_numpy()
    panel_forces = np.array([load.panel_forces_n(p[k], q[k], v[k]) for k in range(len(p))])

    builder = DiagramBuilder()
    models = add_models(builder, scenario)
    plant, bag = models.plant, models.bag
    generalized = np.zeros((plant.num_velocities(), len(p)))
    for i, joint in enumerate(bag.joints):
        generalized[joint.velocity_start(), :] = panel_forces[:, i]
    times = channels["time_s"].to_numpy()
    source = builder.AddSystem(TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold(np.append(times, times[-1] + 1.0),
                                          np.hstack([generalized, generalized[:, -1:]]))))
    builder.Connect(source.get_output_port(), plant.get_applied_generalized_force_input_port())
    bare_sim = Simulator(builder.Build())
    bare_sim.Initialize()
    start = time.perf_counter()
    advance_folded_then_fired(bare_sim, plant, bag, fire, end)
    bare = time.perf_counter() - start
    return {"full_s": full, "bare_plant_s": bare, "ratio": full / bare}


def settle_sharing(config: str = "twg_3_3_3_6_sid2s") -> dict[str, float]:
    """Two design points of one configuration in one process, each run from t = 0 against the
    second started from the first one's settle (``share_settle``): wall seconds and the ratio
    (the reference path over the default one)."""
    from oopdrake import simulate
    from oopdrake.scenario import load_scenario

    points = (["airbag.mass_flow_scale=1.4", "airbag.strap_length_m=0.5"],
              ["airbag.mass_flow_scale=9", "airbag.strap_length_m=0.14"])
    path = ROOT / "scenarios" / f"{config}.yaml"
    start = time.perf_counter()
    for overrides in points:
        simulate.run_scenario(load_scenario(path, overrides))
    reference = time.perf_counter() - start
    simulate._SETTLED.clear()
    start = time.perf_counter()
    for overrides in points:
        simulate.run_scenario(load_scenario(path, overrides), share_settle=True)
    shared = time.perf_counter() - start
    return {"per_run_settle_s": reference, "shared_settle_s": shared,
            "speedup": reference / shared}


def study_speedup() -> dict[str, float]:
    """Wall time of the 24-run study with 1 and 2 workers; largest worker RSS."""
    times = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "oopdrake.cli", "doe",
                            str(ROOT / "scenarios/paper_doe.yaml"), "--out", f"{tmp}/study",
                            "--workers", str(workers), "--no-report", "--quiet"],
                           check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
            times[workers] = time.perf_counter() - start
    rss_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    return {"wall_1_worker_s": times[1], "wall_2_workers_s": times[2],
            "speedup": times[1] / times[2], "peak_rss_mb": rss_mb}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--skip-study", action="store_true", help="skip the 2 × 24-run study")
    args = parser.parse_args()
    result: dict = {"real_time_factor": real_time_factors()}
    sharing = settle_sharing()
    result["settle_sharing_speedup"] = sharing["speedup"]
    result["settle_sharing_detail_s"] = {k: v for k, v in sharing.items() if k != "speedup"}
    overhead = overhead_ratio()
    result["overhead_ratio"] = overhead["ratio"]
    result["overhead_detail_s"] = {k: v for k, v in overhead.items() if k != "ratio"}
    if not args.skip_study:
        study = study_speedup()
        result["speedup_2_workers"] = study["speedup"]
        result["study_wall_s"] = {"1": study["wall_1_worker_s"], "2": study["wall_2_workers_s"]}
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
