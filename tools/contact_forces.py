"""Where the bag pushes the occupant: per-body panel contact forces, split along and across the
deployment axis.

    python tools/contact_forces.py SCENARIO.yaml [--set key=value ...]

A pressurised membrane pushes along its face normal, plus friction. For every occupant body the
panels touch, after the fire time, this prints (N):

* ``axial``: peak force along the deployment axis;
* ``off-axis``: peak force across it;
* ``beyond μ``: peak over time of Σ max(|F_off| − μ·|F_axial|, 0) over the panel patches on the
  body, μ the pair's combined friction: off-axis force that friction cannot explain. The
  rigid panel plates push only along the axis, so it is zero for them; compliant panel boxes
  (``--set airbag.panel_contact=compliant``) sink into soft flesh and push across the axis
  with their side walls;
* ``vented axial`` / ``vented off-axis``: mean (and largest) forces while the bag is vented
  (gauge pressure below 1 kPa after its peak). A vented bag is limp: any force here is a
  model artefact;
* ``impulse``: the axial impulse, N·s (∫ F_axial dt from the fire time). Every run with an
  occupant also reports it per body region (``bag_impulse_<region>_ns``).
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np
from pydrake.systems.framework import EventStatus

from oopdrake.bag.membrane import combined_friction
from oopdrake.scenario import load_scenario
from oopdrake.simulate import (
    add_monitor,
    advance_folded_then_fired,
    build_diagram,
    new_simulator,
)

VENTED_GAUGE_PA = 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--set", action="append", default=[])
    args = parser.parse_args()
    scenario = load_scenario(args.scenario, args.set)
    built = build_diagram(scenario)
    plant = built.plant
    simulator = new_simulator(built)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(root)
    gas_context = built.gas.GetMyContextFromRoot(root)
    inspector = built.scene_graph.model_inspector()
    panels = {body.index() for body in built.bag.panel_bodies(plant)}
    X_WM = plant.CalcRelativeTransform(plant_context, plant.world_frame(),
                                       built.bag.module_frame)
    axis = np.array(X_WM.rotation().col(2))  # a copy: col() views the temporary
    ambient = built.gas.model.p.ambient_pressure_pa
    body_of: dict = {}
    # per step: gauge pressure, and per body [axial, |off-axis|, beyond-friction] sums
    steps: list[tuple[float, dict[str, np.ndarray]]] = []

    mu_of: dict = {}

    def friction(id_m, id_n) -> float:
        """The pair's combined dynamic friction, looked up once per pair."""
        key = (id_m, id_n)
        if key not in mu_of:
            mu_of[key] = combined_friction(inspector, id_m, id_n)
        return mu_of[key]

    def body(geometry_id):
        if geometry_id not in body_of:
            body_of[geometry_id] = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id))
        return body_of[geometry_id]

    def monitor(context) -> EventStatus:
        if context.get_time() < scenario.airbag.fire_time_s:
            return EventStatus.DidNothing()
        results = plant.get_contact_results_output_port().Eval(plant_context)
        per_body: dict[str, np.ndarray] = defaultdict(lambda: np.zeros(3))
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            body_m, body_n = body(surface.id_M()), body(surface.id_N())
            F_M = info.F_Ac_W().translational()  # on the body of geometry M
            if body_m.index() in panels and body_n.index() not in panels:
                name, F = body_n.name(), -F_M
            elif body_n.index() in panels and body_m.index() not in panels:
                name, F = body_m.name(), F_M
            else:
                continue
            axial = float(F @ axis)
            off = float(np.linalg.norm(F - axial * axis))
            mu = friction(surface.id_M(), surface.id_N())
            per_body[name] += (axial, off, max(off - mu * abs(axial), 0.0))
        gauge = built.gas.GetOutputPort("pressure_pa").Eval(gas_context)[0] - ambient
        steps.append((gauge, dict(per_body)))
        return EventStatus.DidNothing()

    add_monitor(simulator, monitor)
    simulator.Initialize()
    advance_folded_then_fired(simulator, plant, built.bag, scenario.airbag.fire_time_s,
                              scenario.duration_s)
    gauge = np.array([g for g, _ in steps])
    vented = np.zeros(len(steps), bool)
    if len(steps):
        vented[int(np.argmax(gauge)):] = True
        vented &= gauge < VENTED_GAUGE_PA
    names = sorted({name for _, per_body in steps for name in per_body})
    mus = sorted({round(m, 3) for m in mu_of.values()})
    print(f"{args.scenario}: panel contact on the occupant, N (μ = {mus}; vented: "
          f"{vented.sum()} steps with gauge < {VENTED_GAUGE_PA:g} Pa after the peak)")
    print(f"{'body':18s} {'axial':>8s} {'off-axis':>9s} {'beyond μ':>9s} "
          f"{'vented axial':>13s} {'vented off-axis mean/max':>25s} {'impulse':>8s}")
    dt = built.plant.time_step()
    for name in names:
        f = np.array([per_body.get(name, np.zeros(3)) for _, per_body in steps])
        v = f[vented] if vented.any() else np.zeros((1, 3))
        impulse = float(np.clip(f[:, 0], 0.0, None).sum() * dt)
        print(f"{name:18s} {f[:, 0].max():8.0f} {f[:, 1].max():9.0f} {f[:, 2].max():9.0f} "
              f"{v[:, 0].mean():13.0f} {v[:, 1].mean():19.0f} /{v[:, 1].max():5.0f} "
              f"{impulse:8.2f}")


if __name__ == "__main__":
    main()
