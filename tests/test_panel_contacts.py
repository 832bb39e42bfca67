"""The panels' patches, read once a step (oopdrake.bag.panel_contacts), are the plant's
contact results: every panel surface, in order, with its area and its force."""

from __future__ import annotations

import numpy as np
from conftest import deploy_at_soft_ball


def test_patches_are_the_panel_surfaces_of_the_contact_results(soft_ball):
    """Step by step against a soft ball: one patch per surface with a panel on one side, in
    the results' order, its area the surface's, its force the one on the panel's body (F_Ac_W
    when the panel is M, its opposite when it is N), and the other geometry the ball's."""
    seen = {"steps": 0, "patches": 0}

    def watch(built, simulator):
        plant, contacts = built.plant, built.airbag.contacts
        panel_of = {gid: i for i, gid in enumerate(built.bag.geometry_ids)}
        plant_context = plant.GetMyContextFromRoot(simulator.get_context())
        contacts_context = contacts.GetMyContextFromRoot(simulator.get_context())

        def monitor(context):
            results = plant.get_contact_results_output_port().Eval(plant_context)
            patches = contacts.GetOutputPort("patches").Eval(contacts_context)
            expected = []
            for k in range(results.num_hydroelastic_contacts()):
                info = results.hydroelastic_contact_info(k)
                s = info.contact_surface()
                F = info.F_Ac_W().translational()
                if s.id_M() in panel_of:
                    expected.append((panel_of[s.id_M()], s.id_N(), s.total_area(), F))
                elif s.id_N() in panel_of:
                    expected.append((panel_of[s.id_N()], s.id_M(), s.total_area(), -F))
            assert patches.panel == [e[0] for e in expected]
            assert patches.other == [e[1] for e in expected]
            assert patches.area_m2 == [e[2] for e in expected]
            assert all(np.array_equal(f, e[3])
                       for f, e in zip(patches.force_on_panel_W, expected, strict=True))
            assert patches.point_panels == []  # compliant panels: no point contact
            seen["steps"] += 1
            seen["patches"] += len(expected)
        return monitor

    deploy_at_soft_ball(soft_ball, watch)
    assert seen["steps"] > 100
    assert seen["patches"] > 100  # the bag does touch the ball
