"""The side-wall spill's closed-form ray casts: known answers, a brute-force check, and the
scene's own point query (oopdrake/bag/raycast.py)."""

from __future__ import annotations

import numpy as np
import pytest

from oopdrake.bag.raycast import (
    box_entry,
    box_hits,
    capsule_entry,
    capsule_hits,
    ellipsoid_entry,
    ellipsoid_hits,
)

TOL = 0.5e-3
X = np.array([1.0, 0.0, 0.0])


def _one(fn, start, direction, length, *params):
    return bool(fn(np.array([start], float), np.asarray(direction, float),
                   np.array([length], float), *params, TOL)[0])


def test_capsule_known_answers():
    """Radius 5 cm, half length 10 cm along z: a ray along x at height z passes the axis at
    its offset y; it holds within r + tol, and only if it is long enough to get there."""
    r, h = 0.05, 0.10
    assert _one(capsule_hits, [-0.3, 0.0, 0.0], X, 0.5, r, h)
    assert _one(capsule_hits, [-0.3, r + 0.5 * TOL, 0.02], X, 0.5, r, h)
    assert not _one(capsule_hits, [-0.3, r + 2 * TOL, 0.02], X, 0.5, r, h)
    assert not _one(capsule_hits, [-0.3, 0.0, 0.0], X, 0.3 - r - 2 * TOL, r, h)
    assert _one(capsule_hits, [-0.3, 0.0, 0.0], X, 0.3 - r + 0.5 * TOL, r, h)
    # Past the end of the axis the cap is a half sphere: z = h + r·cos 45°, y = r·sin 45°
    # is on its surface.
    c = r / np.sqrt(2.0)
    assert _one(capsule_hits, [-0.3, c - 2 * TOL, h + c - 2 * TOL], X, 0.5, r, h)
    assert not _one(capsule_hits, [-0.3, c + TOL, h + c + TOL], X, 0.5, r, h)
    # A ray along the axis, and a zero-length ray inside and outside.
    assert _one(capsule_hits, [0.0, 0.0, 0.5], [0.0, 0.0, -1.0], 0.5 - h - r + TOL, r, h)
    assert _one(capsule_hits, [0.01, 0.0, 0.0], X, 0.0, r, h)
    assert not _one(capsule_hits, [0.2, 0.0, 0.0], X, 0.0, r, h)


def test_box_known_answers():
    """Box of half sizes 4, 5, 6 cm: slab test with every face grown by tol, also for rays
    parallel to a face (zero direction components)."""
    half = np.array([0.04, 0.05, 0.06])
    assert _one(box_hits, [-0.3, 0.0, 0.0], X, 0.5, half)
    assert _one(box_hits, [-0.3, 0.05 + 0.5 * TOL, 0.0], X, 0.5, half)
    assert not _one(box_hits, [-0.3, 0.05 + 2 * TOL, 0.0], X, 0.5, half)
    assert not _one(box_hits, [-0.3, 0.0, 0.0], X, 0.26 - 2 * TOL, half)
    assert _one(box_hits, [-0.3, 0.0, 0.0], X, 0.26 - 0.5 * TOL, half)
    diagonal = np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0)
    assert _one(box_hits, [-0.2, -0.2, 0.0], diagonal, 0.5, half)
    assert not _one(box_hits, [-0.2, -0.1, 0.0], diagonal, 0.5, half)  # passes the corner
    assert _one(box_hits, [0.0, 0.0, 0.0], X, 0.0, half)


def test_ellipsoid_known_answers():
    """Semi-axes 10, 5, 3 cm: a ray along x at offset y holds within b + tol."""
    axes = np.array([0.10, 0.05, 0.03])
    assert _one(ellipsoid_hits, [-0.3, 0.0, 0.0], X, 0.5, axes)
    assert _one(ellipsoid_hits, [-0.3, 0.05 + 0.5 * TOL, 0.0], X, 0.5, axes)
    assert not _one(ellipsoid_hits, [-0.3, 0.05 + 2 * TOL, 0.0], X, 0.5, axes)
    assert not _one(ellipsoid_hits, [-0.3, 0.0, 0.0], X, 0.2 - 2 * TOL, axes)
    assert _one(ellipsoid_hits, [-0.3, 0.0, 0.0], X, 0.2 + 0.5 * TOL, axes)
    assert _one(ellipsoid_hits, [0.0, 0.0, 0.0], X, 0.0, axes)


def _margins(kind: str, points: np.ndarray, params) -> np.ndarray:
    """Signed margin of each point to the grown shape (≤ 0 inside), brute force."""
    if kind == "capsule":
        r, h = params
        z = np.clip(points[..., 2], -h, h)
        gap = points - np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=-1)
        return np.linalg.norm(gap, axis=-1) - (r + TOL)
    if kind == "box":
        (half,) = params
        return np.max(np.abs(points) - (half + TOL), axis=-1)
    (axes,) = params
    return np.linalg.norm(points / (axes + TOL), axis=-1) - 1.0


@pytest.mark.parametrize(("kind", "fn", "params"), [
    ("capsule", capsule_hits, (0.04, 0.08)),
    ("box", box_hits, (np.array([0.03, 0.06, 0.09]),)),
    ("ellipsoid", ellipsoid_hits, (np.array([0.09, 0.05, 0.03]),)),
])
def test_closed_form_matches_a_densely_sampled_segment(kind, fn, params):
    """2000 random segments aimed near the shape: the closed form says hit exactly when some of
    4001 points along the segment lie in the grown shape (segments that only graze it, within
    1e-4 of its surface, are left out: the sampling cannot decide them)."""
    rng = np.random.default_rng(7)
    n = 2000
    starts = rng.uniform(-0.25, 0.25, (n, 3))
    hits = np.zeros(n, dtype=bool)
    expected = np.zeros(n, dtype=bool)
    clear = np.zeros(n, dtype=bool)
    for i in range(n):
        aim = rng.uniform(-0.06, 0.06, 3) - starts[i]  # towards somewhere near the shape
        d = aim / np.linalg.norm(aim)
        length = rng.uniform(0.0, 1.2) * np.linalg.norm(aim)
        hits[i] = fn(starts[i:i + 1], d, np.array([length]), *params, TOL)[0]
        samples = starts[i] + np.linspace(0.0, length, 4001)[:, None] * d
        margin = _margins(kind, samples, params).min()
        expected[i] = margin <= 0.0
        clear[i] = abs(margin) > 1e-4
    assert 200 < expected.sum() < n - 200  # both outcomes well represented
    assert clear.sum() > 0.95 * n
    assert np.array_equal(hits[clear], expected[clear])


@pytest.mark.parametrize(("kind", "fn", "params"), [
    ("capsule", capsule_entry, (0.04, 0.08)),
    ("capsule", capsule_entry, (0.05, 0.0)),  # a sphere
    ("box", box_entry, (np.array([0.03, 0.06, 0.09]),)),
    ("ellipsoid", ellipsoid_entry, (np.array([0.09, 0.05, 0.03]),)),
])
def test_entry_distance_is_the_first_sampled_point_inside(kind, fn, params):
    """2000 random rays: where a ray enters the grown shape is where a dense sampling along it
    first finds a point inside (to the sampling step), 0 from a start inside, and inf for
    a ray that no sample inside 0.6 m finds."""
    rng = np.random.default_rng(11)
    n, reach, count = 2000, 0.6, 6001
    step = reach / (count - 1)
    t = np.linspace(0.0, reach, count)
    starts = rng.uniform(-0.25, 0.25, (n, 3))
    entered = 0
    for i in range(n):
        aim = rng.uniform(-0.07, 0.07, 3) - starts[i]
        d = aim / np.linalg.norm(aim)
        entry = fn(starts[i:i + 1], d, *params, TOL)[0]
        margin = _margins(kind, starts[i] + t[:, None] * d, params)
        inside = np.flatnonzero(margin <= 0.0)
        if inside.size == 0:
            if np.min(np.abs(margin)) > 1e-4:  # not a graze the sampling cannot decide
                assert entry == np.inf or entry > reach - step
            continue
        entered += 1
        assert entry == pytest.approx(t[inside[0]], abs=step)
        if inside[0] == 0:
            assert entry == 0.0
    assert 300 < entered < n - 300


def _sphere_traced_hit(spill, query, p_W: np.ndarray, reach_m: float, steps: int = 24) -> bool:
    """Reference for the closed form: whether the ray from p_W along the deployment axis
    meets an obstacle within ``reach_m``, sphere-traced on the scene's signed distance (a
    grazing ray that needs more steps counts as free)."""
    t = 0.0
    for _ in range(steps):
        found = [r.distance for r in
                 query.ComputeSignedDistanceToPoint(p_W + t * spill._axis, reach_m - t + TOL)
                 if r.id_G not in spill._ignored]
        if not found:
            return False
        d = min(found)
        if d <= TOL:
            return True
        t += d
        if t > reach_m:
            return False
    return False


def test_closed_form_agrees_with_the_scene_point_query():
    """In the SID-IIs vehicle scene (boxes, capsules, ellipsoids), 600 random rays from the
    bag's side: wherever the closed form and sphere tracing on Drake's point query disagree,
    Drake's point query itself, sampled densely along the ray, finds the obstacle within the
    tolerance; i.e. only the sphere trace's give-up on grazing rays differs, and every ray
    that sphere tracing holds the closed form holds too."""

    from oopdrake.scenario import load_scenario
    from oopdrake.simulate import build_diagram, new_simulator

    scenario = load_scenario("scenarios/twg_3_3_3_6_sid2s.yaml",
                             ["airbag.strap_length_m=0.5", "airbag.panel_rows=4",
                              "airbag.panel_cols=5"])
    built = build_diagram(scenario)
    simulator = new_simulator(built)
    simulator.Initialize()
    query = built.scene_graph.get_query_output_port().Eval(
        built.scene_graph.GetMyContextFromRoot(simulator.get_context()))
    spill = built.airbag.spill
    assert spill._primitives is not None  # the scene is all boxes, capsules, ellipsoids
    rng = np.random.default_rng(3)
    n = 600
    local = np.column_stack([rng.uniform(-0.15, 0.15, n), rng.uniform(-0.15, 0.15, n),
                             rng.uniform(0.0, 0.3, n)])
    starts = built.airbag.X_WM.multiply(local.T).T
    reach = rng.uniform(0.0, 0.5, n)
    closed = spill.rays_hit(query, starts, reach)
    # Skipping the obstacles clear of the rays' box changes no answer, also for a bundle of
    # short rays near the bag, where most of the scene is skipped.
    assert np.array_equal(spill.rays_hit(query, starts, reach, cull=False), closed)
    near = built.airbag.X_WM.multiply(np.column_stack([local[:, :2] * 0.5, local[:, 2] * 0.3]).T).T
    short = reach * 0.2
    assert np.array_equal(spill.rays_hit(query, near, short),
                          spill.rays_hit(query, near, short, cull=False))
    traced = np.array([_sphere_traced_hit(spill, query, p, r)
                       for p, r in zip(starts, reach, strict=True)])
    assert closed.sum() > 100
    assert not np.any(traced & ~closed)
    for i in np.flatnonzero(closed & ~traced):
        distances = [min([r.distance for r in query.ComputeSignedDistanceToPoint(
            starts[i] + t * spill._axis, 0.05) if r.id_G not in spill._ignored] or [1.0])
            for t in np.linspace(0.0, reach[i], 300)]
        assert min(distances) <= 2 * TOL
