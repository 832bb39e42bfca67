"""Shared test fixtures."""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import sys
import types
from collections.abc import Iterator
from types import SimpleNamespace

import pytest

#: The pyisomme release the ISO-MME tests compare against (requirements-compare.txt).
PYISOMME_VERSION = "1.1.0"


@pytest.fixture(scope="session")
def piso() -> Iterator[SimpleNamespace]:
    """What the tests use of pyisomme, loaded without its package ``__init__`` (which imports
    plotting/report modules whose pinned dependencies are not installed): the ISO-MME reader
    ``Isomme``, ``Code``, ``Channel`` and the Nij, MOCy and VC calculations."""
    spec = importlib.util.find_spec("pyisomme")
    if spec is None or not spec.submodule_search_locations:
        pytest.fail(
            "pyisomme is not installed; run: pip install --no-deps -r requirements-compare.txt"
        )
    assert importlib.metadata.version("pyisomme") == PYISOMME_VERSION

    def ours(name: str) -> bool:
        return name == "pyisomme" or name.startswith("pyisomme.")

    saved = {k: v for k, v in sys.modules.items() if ours(k)}
    for k in saved:
        del sys.modules[k]
    stub = types.ModuleType("pyisomme")
    stub.__path__ = list(spec.submodule_search_locations)
    stub.__spec__ = spec
    sys.modules["pyisomme"] = stub
    try:
        calculate = "pyisomme.calculate."
        yield SimpleNamespace(
            Isomme=importlib.import_module("pyisomme.isomme").Isomme,
            Code=importlib.import_module("pyisomme.code").Code,
            Channel=importlib.import_module("pyisomme.channel").Channel,
            calculate_neck_nij=importlib.import_module(calculate + "neck_nij").calculate_neck_nij,
            calculate_neck_MOCy=importlib.import_module(calculate + "neck_moc").calculate_neck_MOCy,
            calculate_vc=importlib.import_module(calculate + "vc").calculate_vc,
        )
    finally:
        for k in [k for k in sys.modules if ours(k)]:
            del sys.modules[k]
        sys.modules.update(saved)


#: Module fixtures that run simulations: the tests sharing one of them stay on one worker when
#: the suite runs in parallel (pytest-xdist ``--dist loadgroup``), so each runs once.
SHARED_RUNS = ("twg_runs", "hiii3yo_corners", "heidelberg_sweep", "baseline",
               "child_pendulums", "replay", "free", "blocked")


#: The modules whose simulations take most of the suite, started first so that in a parallel
#: run (``-n 2``) the short tests fill in around them instead of waiting behind them.
LONGEST_FIRST = ("test_scenarios", "test_reliability", "test_doe_batch")


def pytest_collection_modifyitems(config, items) -> None:
    """Group the tests of each shared simulation fixture (see SHARED_RUNS); longest first."""
    def rank(item) -> int:
        name = item.module.__name__.rsplit(".", 1)[-1]
        return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: the order within a module is kept
    for item in items:
        shared = [name for name in SHARED_RUNS if name in item.fixturenames]
        if shared:
            item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}.{shared[0]}"))


#: A soft ball (flesh-like 300 kPa, Ø 12 cm) for the free-deployment bag to press.
SOFT_BALL_SDF = """<?xml version="1.0"?>
<sdf version="1.9"><model name="ball"><link name="ball">
  <collision name="ball"><geometry><sphere><radius>0.06</radius></sphere></geometry>
    <drake:proximity_properties>
      <drake:compliant_hydroelastic/><drake:hydroelastic_modulus>3e5</drake:hydroelastic_modulus>
      <drake:mesh_resolution_hint>0.01</drake:mesh_resolution_hint>
      <drake:mu_dynamic>0.5</drake:mu_dynamic><drake:mu_static>0.5</drake:mu_static>
      <drake:hunt_crossley_dissipation>1.0</drake:hunt_crossley_dissipation>
      <drake:relaxation_time>0.001</drake:relaxation_time>
    </drake:proximity_properties></collision>
</link></model></sdf>
"""


def deploy_at_soft_ball(soft_ball: str, watch) -> None:
    """Deploy scenarios/free_deployment.yaml's bag for 30 ms at the :func:`soft_ball`, with
    ``watch(built, simulator)``'s monitor run after every step."""
    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import (
        add_monitor,
        advance_folded_then_fired,
        build_diagram,
        new_simulator,
    )

    scenario = load_scenario("scenarios/free_deployment.yaml", [soft_ball, "duration_s=0.03"])
    built = build_diagram(scenario)
    simulator = new_simulator(built)
    add_monitor(simulator, watch(built, simulator))
    simulator.Initialize()
    advance_folded_then_fired(simulator, built.plant, built.bag, 0.0, scenario.duration_s)


@pytest.fixture
def soft_ball(tmp_path) -> str:
    """A ``directives=`` override for scenarios/free_deployment.yaml: the wall and the soft
    ball 8 cm in front of it, 4 cm beside and 3 cm above the bag's centre."""
    sdf = tmp_path / "ball.sdf"
    sdf.write_text(SOFT_BALL_SDF, encoding="utf-8")
    model = "{add_model: {name: ball, file: 'file://" + str(sdf) + "'}}"
    return ("directives=[{add_directives: {file: package://oopdrake/directives/"
            "free_deployment.dmd.yaml}}, " + model + ", {add_weld: {parent: world, "
            "child: ball::ball, X_PC: {translation: [0.14, 0.04, 0.93]}}}]")
