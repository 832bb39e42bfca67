"""The sound lobe's section (oopdrake.bag.lobe_section) and the shadows it is cut by
(oopdrake.bag.raycast): known answers, brute force and the virtual work of its loads."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from oopdrake.bag import lobe_kernel
from oopdrake.bag.lobe_section import Obstacle, sections, stadium_m2
from oopdrake.bag.raycast import box_entry, capsule_entry, ellipsoid_entry

L = 0.30
Q_STAR = 2 * L / math.pi
AXIS = np.array([0.0, 0.0, 1.0])

SHAPES = {
    "box": (box_entry, lobe_kernel.BOX, (np.array([0.05, 0.08, 0.03]),)),
    "capsule": (capsule_entry, lobe_kernel.CAPSULE, (0.04, 0.07)),
    "ellipsoid": (ellipsoid_entry, lobe_kernel.ELLIPSOID, (np.array([0.06, 0.04, 0.09]),)),
}


def _kernel_params(params: tuple) -> np.ndarray:
    """The kernel's three shape numbers of a shape's parameters."""
    values = np.concatenate([np.atleast_1d(np.asarray(v, float)) for v in params])
    return np.concatenate([values, np.zeros(3 - len(values))])


def _radius(kind: str, params: tuple) -> float:
    if kind == "capsule":
        return params[0] + params[1] + 1e-3
    return float(np.linalg.norm(params[0])) + 1e-3


@pytest.mark.parametrize("kind", sorted(SHAPES))
def test_a_shadow_is_where_the_axial_lines_meet_the_shape(kind):
    """The shadow interval on a line equals the set of its points whose full axial line meets
    the shape, found by dense sampling (shapes in random orientations)."""
    entry, code, params = SHAPES[kind]
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(20):
        R = Rotation.random(random_state=rng).as_matrix()
        a = R.T @ AXIS
        n = np.cross(a, rng.normal(size=3))
        n /= np.linalg.norm(n)
        p0 = rng.uniform(-0.08, 0.08, 3) - 0.5 * a  # half a metre below, so lines start outside
        s = np.linspace(-0.3, 0.3, 60001)
        pts = p0[None, :] + s[:, None] * n[None, :]
        met = np.isfinite(entry(pts, a, *params, 0.0))
        lo, hi = lobe_kernel.shadow(code, _kernel_params(params), p0, n, a)
        if met.any():
            assert lo == pytest.approx(s[met].min(), abs=2e-5)
            assert hi == pytest.approx(s[met].max(), abs=2e-5)
            checked += 1
        else:
            assert not lo < hi - 2e-5
    assert checked >= 8


def _plate(gap_m: float, x_edge_m: float = 1.0, body: int = 7) -> Obstacle:
    """A plate 2 cm thick whose underside is gap_m above the mount, spanning x < x_edge."""
    half = np.array([0.5, 0.5, 0.01])
    return Obstacle("box", (half,), np.eye(3), np.array([x_edge_m - 0.5, 0.0, gap_m + 0.01]),
                    body, float(np.linalg.norm(half)) + 1e-3)


def _lines(count: int = 5):
    p0 = np.column_stack([np.zeros(count), np.linspace(-0.05, 0.05, count), np.zeros(count)])
    n = np.tile([1.0, 0.0, 0.0], (count, 1))
    return p0, n


def test_a_free_lobe_and_a_covering_plate_give_the_plain_stadium():
    """No obstacle: S = g(h) and ∂S/∂h = its flat part L/2 − πh/4. A plate covering the whole
    section at a gap d < h: S = g(d), nothing on the edge panel, and its push on the plate is
    the flat part f = L/2 − πd/4 along the axis (pressure × contact per unit edge)."""
    p0, n = _lines()
    h = np.full(len(p0), 0.8 * Q_STAR)
    free = sections(p0, n, AXIS, h, L, [])
    assert np.allclose(free.section_m2, stadium_m2(h, L), rtol=1e-12)
    assert np.allclose(free.dsection_dh_m, 0.5 * L - 0.25 * math.pi * h, rtol=1e-12)
    assert len(free.load_point) == 0
    d = 0.05
    covered = sections(p0, n, AXIS, h, L, [_plate(d)])
    assert np.allclose(covered.section_m2, stadium_m2(d, L), rtol=1e-9)
    assert np.allclose(covered.dsection_dh_m, 0.0)
    f = 0.5 * L - 0.25 * math.pi * d
    assert np.allclose(covered.contact_m, f, rtol=1e-9)
    push = np.array([covered.load_W[covered.load_point == k].sum(axis=0)
                     for k in range(len(p0))])
    assert np.allclose(push, f * AXIS, rtol=1e-9, atol=1e-12)
    assert (covered.load_body == 7).all()


@pytest.mark.parametrize("h_share, d, e", [(0.5, 0.03, 0.04), (0.9, 0.04, 0.06)])
def test_a_plate_ending_inside_the_section_is_pushed_into_its_flank(h_share, d, e):
    """A plate at gap d over the first e of the section, the lobe h thick beyond. Its rim
    stands where its fabric runs out, s + π/4·τ(s) = L/2: beyond the plate at the free lobe's
    f_h = L/2 − πh/4 when e < f_h (S = d·e + h·(f_h − e) + πh²/8, the plate's flank pushed
    back by h − d), else lodged at the plate's edge with a rim t_r = 4/π·(L/2 − e) between d
    and h (S = d·e + π·t_r²/8, the flank pushed by t_r − d). Either way the plate is pushed
    along the axis by e, the flat part on it, and never pulled."""
    p0, n = _lines()
    h = np.full(len(p0), h_share * Q_STAR)
    out = sections(p0, n, AXIS, h, L, [_plate(d, x_edge_m=e)])
    f_h = 0.5 * L - 0.25 * math.pi * h
    free = e < f_h[0]
    if free:
        expected = d * e + h * (f_h - e) + math.pi * h * h / 8
        flank, rim_at, dsdh = h - d, f_h, f_h - e
    else:
        t_r = 4 / math.pi * (0.5 * L - e)
        assert d < t_r < h[0]
        expected = d * e + math.pi * t_r * t_r / 8 + 0 * h
        flank, rim_at, dsdh = t_r - d + 0 * h, np.full(len(p0), e), 0 * h
    assert np.allclose(out.section_m2, expected, rtol=1e-9)
    assert np.allclose(out.flat_m, rim_at, rtol=1e-9)
    assert np.allclose(out.dsection_dh_m, dsdh, atol=1e-12)
    assert np.allclose(out.contact_m, e, rtol=1e-9)
    for k in range(len(p0)):
        push = out.load_W[out.load_point == k].sum(axis=0)
        assert push == pytest.approx(np.array([-flank[k], 0.0, e]), abs=1e-9)


def _random_scene(rng, count: int = 3) -> list[Obstacle]:
    """Boxes, capsules and ellipsoids in random poses over the sections."""
    out = []
    for i in range(count):
        kind = ("box", "capsule", "ellipsoid")[i % 3]
        params = SHAPES[kind][2]
        R = Rotation.random(random_state=rng).as_matrix()
        p = np.array([rng.uniform(0.02, 0.12), rng.uniform(-0.05, 0.05), rng.uniform(0.06, 0.12)])
        out.append(Obstacle(kind, params, R, p, 10 + i, _radius(kind, params)))
    return out


def _moved(o: Obstacle, dx: np.ndarray, dtheta: np.ndarray) -> Obstacle:
    """The obstacle displaced by dx and turned by dtheta about its own origin (world)."""
    R = Rotation.from_rotvec(dtheta).as_matrix()
    return Obstacle(o.kind, o.params, R @ o.R_WG, o.p_WG + dx, o.body, o.radius_m)


def test_the_loads_are_the_virtual_work_of_the_section():
    """For random scenes of the three shapes, the loads' virtual work under each body's small
    translation and rotation equals the change of S (central differences), and ∂S/∂h is the
    change of S with h: the gas's p·dV is the work it does on the bodies and the panels. (The
    outlines' slopes across a line are taken over a strip of 1 µm here, the line's own.)"""
    rng = np.random.default_rng(5)
    p0 = np.column_stack([np.zeros(24), np.linspace(-0.09, 0.09, 24), np.zeros(24)])
    n = np.tile([1.0, 0.0, 0.0], (24, 1))
    h = rng.uniform(0.3, 1.0, 24) * Q_STAR
    eps = 1e-6
    checked = 0
    for _ in range(6):
        scene = _random_scene(rng)
        base = sections(p0, n, AXIS, h, L, scene, points=12, strip_m=1e-6)
        for j, o in enumerate(scene):
            for mode in range(6):
                v = np.zeros(6)
                v[mode] = 1.0
                r_W = base.load_at_W - o.p_WG[None, :]
                mine = base.load_body == o.body
                vel = np.where(mine[:, None], v[3:][None, :] + np.cross(v[:3], r_W), 0.0)
                predicted = base.rate_m2_per_s(vel)
                plus = [_moved(x, v[3:] * eps, v[:3] * eps) if i == j else x
                        for i, x in enumerate(scene)]
                minus = [_moved(x, -v[3:] * eps, -v[:3] * eps) if i == j else x
                         for i, x in enumerate(scene)]
                numeric = (sections(p0, n, AXIS, h, L, plus, points=12).section_m2
                           - sections(p0, n, AXIS, h, L, minus, points=12).section_m2) / (2 * eps)
                scale = 0.5 * L  # the flat part's order: a load of 5e-4 of it is negligible
                assert np.allclose(predicted, numeric, atol=5e-4 * scale), (o.kind, mode)
                checked += int(np.abs(numeric).max() > 1e-3)
        dh = 1e-7
        numeric_h = (sections(p0, n, AXIS, h + dh, L, scene, points=12).section_m2
                     - sections(p0, n, AXIS, h - dh, L, scene, points=12).section_m2) / (2 * dh)
        assert np.allclose(base.dsection_dh_m, numeric_h, atol=5e-4 * 0.5 * L)
    assert checked > 20


def test_the_section_converges_to_the_integral_of_its_thickness():
    """S against a brute-force integral of τ(s) = min(d(s), h) on 20 000 points per line, for
    random scenes; and 4 points per piece are within 1 % of it."""
    rng = np.random.default_rng(8)
    p0 = np.column_stack([np.zeros(12), np.linspace(-0.08, 0.08, 12), np.zeros(12)])
    n = np.tile([1.0, 0.0, 0.0], (12, 1))
    h = np.full(12, 0.9 * Q_STAR)
    for _ in range(4):
        scene = _random_scene(rng)
        fine = sections(p0, n, AXIS, h, L, scene, points=16)
        coarse = sections(p0, n, AXIS, h, L, scene, points=4)
        for k in range(len(p0)):
            f = fine.flat_m[k]
            s = (np.arange(20000) + 0.5) / 20000 * f
            tau = np.minimum(_depth(scene, p0[k][None, :] + s[:, None] * n[k][None, :]), h[k])
            rim = 4 / math.pi * (0.5 * L - f)
            brute = tau.mean() * f + math.pi * rim ** 2 / 8
            # The rim stands where the fabric runs out: at the first s where s + π/4·τ(s)
            # reaches L/2 (brute force on the same line), or lodged at an outline.
            grid = np.linspace(0.0, 0.5 * L, 30001)
            tau_g = np.minimum(_depth(scene, p0[k][None, :] + grid[:, None] * n[k][None, :]),
                               h[k])
            first = grid[np.argmax(grid + 0.25 * math.pi * tau_g >= 0.5 * L)]
            assert f == pytest.approx(first, abs=2e-5)
            assert coarse.flat_m[k] == pytest.approx(f, abs=1e-9)
            assert fine.section_m2[k] == pytest.approx(brute, rel=2e-4)
            assert coarse.section_m2[k] == pytest.approx(brute, rel=1e-2)


def _depth(scene: list[Obstacle], p_W: np.ndarray) -> np.ndarray:
    """Depth of the nearest obstacle along the axis from each point (m, inf for none)."""
    best = np.full(len(p_W), np.inf)
    for o in scene:
        entry = SHAPES[o.kind][0]
        best = np.minimum(best, entry((p_W - o.p_WG) @ o.R_WG, o.R_WG.T @ AXIS, *o.params, 0.0))
    return best
