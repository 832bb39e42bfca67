"""One scenario run from file to results folder: the unit of work of `oopdrake run` and batches."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from oopdrake.results import check_out_dir, summary_dict, write_results
from oopdrake.scenario import Scenario, load_scenario, scenario_parameters
from oopdrake.simulate import RunResult, run_scenario


def _write_isomme(folder: Path, name: str, scenario, channels) -> None:
    """ISO-MME export of the dummy and bag channels into ``folder/isomme``."""
    from oopdrake.isomme import default_channel_map, write_isomme
    from oopdrake.occupant import dummies

    spec = dummies.get(scenario.dummy)
    side = scenario.occupant.struck_side or spec.struck_side
    test_name = re.sub(r"[^A-Za-z0-9_-]", "-", name)  # it names the ISO-MME files
    write_isomme(folder / "isomme", test_name, channels, scenario.dummy,
                 channel_map=default_channel_map(struck_side=side))


def run_to_folder(scenario_path: str | Path, overrides: Sequence[str], out_dir: str | Path,
                  meshcat=None, realtime_rate: float = 0.0,
                  publish_period_s: float | None = None, name: str | None = None,
                  scenario: Scenario | None = None, all_channels: bool = False,
                  isomme: bool = False, share_settle: bool = False) -> tuple[RunResult, dict]:
    """Load, simulate and write one run; returns the result and the summary written.

    ``share_settle``: start from this process's settle of the same configuration (see
    :func:`oopdrake.simulate.run_scenario`; the same numbers as a run of its own).

    ``all_channels`` also stores every panel's travel, velocity and contact patch area;
    ``isomme`` adds the ISO-MME export of the dummy channels (``isomme/``).

    User errors (bad file, field, value, output path) raise UserError before anything is
    simulated or written. The folder appears only when complete (see ``write_results``).
    ``scenario`` is the already loaded scenario of ``scenario_path`` and ``overrides``, if any.
    """
    from oopdrake.plots import plot_bag, plot_dummy

    if scenario is None:
        scenario = load_scenario(scenario_path, overrides)
    out = Path(out_dir)
    check_out_dir(out)
    result = run_scenario(scenario, meshcat=meshcat, realtime_rate=realtime_rate,
                          publish_period_s=publish_period_s, share_settle=share_settle)
    summary = summary_dict(name or Path(scenario_path).stem, result.status, result.reason,
                           scenario_parameters(scenario), result.metrics)
    full = result.metrics.get("bag_full_volume_m3")
    writers = []
    if len(result.channels) > 1:
        writers.append(lambda d: plot_bag(result.channels, d / "bag.png", full))
        if scenario.dummy:
            writers.append(lambda d: plot_dummy(result.channels, d,
                                                scenario.airbag.fire_time_s))
            if isomme:
                writers.append(lambda d: _write_isomme(d, summary["scenario"], scenario,
                                                       result.channels))
    write_results(out, summary, result.channels, writers, all_channels=all_channels)
    return result, summary
