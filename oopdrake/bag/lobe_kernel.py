"""The lobe sections' compiled kernel (numba): :func:`oopdrake.bag.lobe_section.sections`.

One section line at a time, in scalar code: the obstacles' shadows on the line, the points
between which the lobe's thickness is smooth (outlines, chords at the depths 0 and h, a box's
face switches, a capsule's junctions, crossovers of two bodies' depths by bisection), the rim
where the fabric runs out, the Gauss integral and the loads. The algorithm and its physics are
documented in :mod:`oopdrake.bag.lobe_section`; this module only makes it fast (a step's
sections in a few milliseconds instead of tens of numpy calls per obstacle).

Obstacle kinds: 0 box (half sizes), 1 capsule (radius, half length, –), 2 ellipsoid (semi-axes).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

BOX, CAPSULE, ELLIPSOID = 0, 1, 2
#: Owners of a piece of the section that no obstacle sets: the lobe's cap (τ = h) and a ray
#: starting inside an obstacle (τ = 0).
CAP, INSIDE = -2, -3
#: How far inside / outside a mark the thickness is read, m (numerical choice: far below any
#: body's size, far above round-off at 0.3 m).
NUDGE_M = 1e-7
#: Bisection steps locating a crossover of two bodies' depths (2⁻³⁰ of the piece).
CROSS_ITERATIONS = 30
#: Most false-position (Illinois) steps for a rim standing inside a piece.
RIM_ITERATIONS = 60
#: Smallest |N·a| of a surface-pressure point (against a division by zero only: the cosine
#: map gives a grazing point a weight that vanishes as fast; a floor of 1e-3 put a 1.4e-4
#: error into the virtual work).
MIN_COSINE = 1e-9
_INF = np.inf


@njit(cache=True)
def _quad(a, b, c):
    """[lo, hi] where a·t² + 2·b·t + c ≤ 0 (a > 0); (inf, −inf) where never."""
    disc = b * b - a * c
    if disc < 0.0:
        return _INF, -_INF
    root = math.sqrt(disc)
    return (-b - root) / a, (-b + root) / a


@njit(cache=True)
def _slab(p, u, half):
    """[lo, hi] where |p + t·u| ≤ half."""
    if abs(u) < 1e-15:
        if abs(p) <= half:
            return -_INF, _INF
        return _INF, -_INF
    t1 = (-half - p) / u
    t2 = (half - p) / u
    return min(t1, t2), max(t1, t2)


@njit(cache=True)
def _first(lo, hi):
    first = max(lo, 0.0)
    return first if first <= hi else _INF


@njit(cache=True)
def _dot(x, y):
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]


@njit(cache=True)
def entry(kind, prm, p, d):
    """Distance along the unit ray p + t·d (shape frame) at which it enters the shape (0 from
    inside, inf for a miss)."""
    if kind == BOX:
        lo, hi = -_INF, _INF
        for k in range(3):
            l1, h1 = _slab(p[k], d[k], prm[k])
            lo, hi = max(lo, l1), min(hi, h1)
        return _first(lo, hi)
    if kind == ELLIPSOID:
        o0, o1, o2 = p[0] / prm[0], p[1] / prm[1], p[2] / prm[2]
        v0, v1, v2 = d[0] / prm[0], d[1] / prm[1], d[2] / prm[2]
        lo, hi = _quad(v0 * v0 + v1 * v1 + v2 * v2, o0 * v0 + o1 * v1 + o2 * v2,
                       o0 * o0 + o1 * o1 + o2 * o2 - 1.0)
        return _first(lo, hi)
    r, hl = prm[0], prm[1]
    best = _INF
    for z in (-hl, hl):
        w0, w1, w2 = p[0], p[1], p[2] - z
        lo, hi = _quad(1.0, w0 * d[0] + w1 * d[1] + w2 * d[2],
                       w0 * w0 + w1 * w1 + w2 * w2 - r * r)
        best = min(best, _first(lo, hi))
    if hl > 0.0:
        a = d[0] * d[0] + d[1] * d[1]
        c = p[0] * p[0] + p[1] * p[1] - r * r
        if a <= 1e-18:
            lo, hi = (-_INF, _INF) if c <= 0.0 else (_INF, -_INF)
        else:
            lo, hi = _quad(a, p[0] * d[0] + p[1] * d[1], c)
        l2, h2 = _slab(p[2], d[2], hl)
        best = min(best, _first(max(lo, l2), min(hi, h2)))
    return best


@njit(cache=True)
def surface(kind, prm, x):
    """(outward unit normal, part of the surface) at a point x on it (shape frame)."""
    n = np.zeros(3)
    if kind == BOX:
        k, worst = 0, -_INF
        for i in range(3):
            gap = abs(x[i]) - prm[i]
            if gap > worst:
                k, worst = i, gap
        n[k] = 1.0 if x[k] > 0.0 else -1.0
        return n, 2 * k + (1 if x[k] > 0.0 else 0)
    if kind == ELLIPSOID:
        for i in range(3):
            n[i] = x[i] / (prm[i] * prm[i])
        part = 0
    else:
        z = min(max(x[2], -prm[1]), prm[1])
        n[0], n[1], n[2] = x[0], x[1], x[2] - z
        part = 0 if x[2] < -prm[1] else (2 if x[2] > prm[1] else 1)
    norm = math.sqrt(_dot(n, n))
    if norm > 0.0:
        n /= norm
    return n, part


@njit(cache=True)
def shadow(kind, prm, p0, n, a):
    """[lo, hi] of s on the line p0 + s·n (n ⊥ a, unit) whose axial line meets the shape."""
    if kind == ELLIPSOID:
        o = p0 / prm
        m = n / prm
        v = a / prm
        vv, ov, mv = _dot(v, v), _dot(o, v), _dot(m, v)
        qa = max(vv * _dot(m, m) - mv * mv, 1e-30)
        return _quad(qa, vv * _dot(o, m) - ov * mv, vv * (_dot(o, o) - 1.0) - ov * ov)
    if kind == BOX:
        lo, hi = -_INF, _INF
        g = np.zeros((3, 3))
        for i in range(3):
            g[i, i] = prm[i]
            ga = prm[i] * a[i]
            for c in range(3):
                g[i, c] -= ga * a[c]
        for i in range(3):
            norm = math.sqrt(_dot(g[i], g[i]))
            if norm < 1e-12:
                continue
            u = g[i] / norm
            nu = np.array([a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2],
                           a[0] * u[1] - a[1] * u[0]])
            support = abs(_dot(g[0], nu)) + abs(_dot(g[1], nu)) + abs(_dot(g[2], nu))
            l1, h1 = _slab(_dot(p0, nu), _dot(n, nu), support)
            lo, hi = max(lo, l1), min(hi, h1)
        return lo, hi
    r, hl = prm[0], prm[1]
    lo, hi = _INF, -_INF
    for z in (-hl, hl):
        w = p0.copy()
        w[2] -= z
        wa = _dot(w, a)
        w -= wa * a
        l1, h1 = _quad(1.0, _dot(w, n), _dot(w, w) - r * r)
        if l1 <= h1:
            lo, hi = min(lo, l1), max(hi, h1)
    span = 2.0 * hl  # the axis segment (0, 0, ±hl), its shadow ⊥ a
    e = np.array([-a[2] * span * a[0], -a[2] * span * a[1], span - a[2] * span * a[2]])
    length = math.sqrt(_dot(e, e))
    if length > 1e-12:
        u = e / length
        nu = np.array([a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2],
                       a[0] * u[1] - a[1] * u[0]])
        w = p0.copy()
        w[2] += hl
        l1, h1 = _slab(_dot(w, nu), _dot(n, nu), r)
        l2, h2 = _slab(_dot(w, u) - 0.5 * length, _dot(n, u), 0.5 * length)
        l3, h3 = max(l1, l2), min(h1, h2)
        if l3 <= h3:
            lo, hi = min(lo, l3), max(hi, h3)
    return lo, hi


@njit(cache=True)
def chord(kind, prm, p, u):
    """[lo, hi] where the line p + t·u (unit) is inside the shape."""
    if kind == BOX:
        lo, hi = -_INF, _INF
        for k in range(3):
            l1, h1 = _slab(p[k], u[k], prm[k])
            lo, hi = max(lo, l1), min(hi, h1)
        return lo, hi
    if kind == ELLIPSOID:
        o = p / prm
        v = u / prm
        return _quad(max(_dot(v, v), 1e-30), _dot(o, v), _dot(o, o) - 1.0)
    r, hl = prm[0], prm[1]
    lo, hi = _INF, -_INF
    for z in (-hl, hl):
        w = p.copy()
        w[2] -= z
        l1, h1 = _quad(1.0, _dot(w, u), _dot(w, w) - r * r)
        if l1 <= h1:
            lo, hi = min(lo, l1), max(hi, h1)
    a = u[0] * u[0] + u[1] * u[1]
    c = p[0] * p[0] + p[1] * p[1] - r * r
    if a > 1e-30:
        l1, h1 = _quad(a, p[0] * u[0] + p[1] * u[1], c)
    elif c <= 0.0:
        l1, h1 = -_INF, _INF
    else:
        l1, h1 = _INF, -_INF
    l2, h2 = _slab(p[2], u[2], hl)
    l3, h3 = max(l1, l2), min(h1, h2)
    if l3 <= h3:
        lo, hi = min(lo, l3), max(hi, h3)
    return lo, hi


@njit(cache=True)
def kinks(kind, prm, p0, n, a, out):
    """Where the axial ray's entry moves to another part of the surface along p0 + s·n: a
    box's face switches (3), a capsule's junction crossings (4); written to ``out``, nan for
    none; returns how many slots were written."""
    for i in range(out.shape[0]):
        out[i] = np.nan
    if kind == BOX:
        slot = 0
        for i, j in ((0, 1), (0, 2), (1, 2)):
            if abs(a[i]) >= 1e-15 and abs(a[j]) >= 1e-15:
                si, sj = (1.0 if a[i] > 0 else -1.0), (1.0 if a[j] > 0 else -1.0)
                c0 = (-si * prm[i] - p0[i]) / a[i] - (-sj * prm[j] - p0[j]) / a[j]
                c1 = -n[i] / a[i] + n[j] / a[j]
                if abs(c1) > 1e-15:
                    out[slot] = -c0 / c1
            slot += 1
        return 3
    if kind == CAPSULE:
        r, hl = prm[0], prm[1]
        big_a = a[0] * a[0] + a[1] * a[1]
        slot = 0
        for z in (-hl, hl):
            if abs(a[2]) < 1e-12:
                if abs(n[2]) > 1e-15:
                    out[slot] = (z - p0[2]) / n[2]
                slot += 2
                continue
            t0, t1 = (z - p0[2]) / a[2], -n[2] / a[2]
            b0 = p0[0] * a[0] + p0[1] * a[1]
            b1 = n[0] * a[0] + n[1] * a[1]
            c0 = p0[0] * p0[0] + p0[1] * p0[1] - r * r
            c1 = 2.0 * (p0[0] * n[0] + p0[1] * n[1])
            c2 = n[0] * n[0] + n[1] * n[1]
            q2 = big_a * t1 * t1 + 2.0 * b1 * t1 + c2
            q1 = 2.0 * big_a * t0 * t1 + 2.0 * (b0 * t1 + b1 * t0) + c1
            q0 = big_a * t0 * t0 + 2.0 * b0 * t0 + c0
            if abs(q2) > 1e-14 * (abs(q1) + abs(q0) + 1e-300):
                disc = q1 * q1 - 4.0 * q2 * q0
                if disc >= 0.0:
                    root = math.sqrt(disc)
                    out[slot] = (-q1 - root) / (2.0 * q2)
                    out[slot + 1] = (-q1 + root) / (2.0 * q2)
            elif abs(q1) > 0.0:
                out[slot] = -q0 / q1
            slot += 2
        return 4
    return 0


# --- one line ---------------------------------------------------------------------------

@njit(cache=True)
def _depth_j(j, s, p0g, ng, ag, kinds, prm):
    """Depth of obstacle j's surface along the axis from s on the line (its frame)."""
    p = p0g[j] + s * ng[j]
    return entry(kinds[j], prm[j], p, ag[j])


@njit(cache=True)
def _nearest(s, live, lo, hi, p0g, ng, ag, kinds, prm, h):
    """(depth, owner, part): the nearest obstacle at s (owner CAP where d ≥ h, INSIDE where
    d ≤ 0)."""
    best, who = _INF, -1
    for j in range(live.shape[0]):
        if not live[j] or s < lo[j] - 1e-9 or s > hi[j] + 1e-9:
            continue
        t = _depth_j(j, s, p0g, ng, ag, kinds, prm)
        if t < best:
            best, who = t, j
    if best >= h:
        return best, CAP, 0, who
    if best <= 0.0:
        return best, INSIDE, 0, who
    p = p0g[who] + s * ng[who] + best * ag[who]
    _, part = surface(kinds[who], prm[who], p)
    return best, who, part, who


@njit(cache=True)
def _tau_owned(owner, s, p0g, ng, ag, kinds, prm, h):
    if owner == CAP:
        return h
    if owner == INSIDE:
        return 0.0
    return min(_depth_j(owner, s, p0g, ng, ag, kinds, prm), h)


@njit(cache=True)
def _sort_marks(marks, tags, m):
    order = np.argsort(marks[:m], kind="mergesort")
    marks[:m] = marks[:m][order]
    tags[:m] = tags[:m][order]


@njit(cache=True)
def sections_kernel(p0, n, a, h_all, big_l, strip, kinds, prm, rot, pos, body, radius,
                    xi_s, w_s, out_s, out_dsdh, out_contact, out_flat,
                    ld_point, ld_body, ld_at, ld_vec, ld_flank):
    """The sections of all lines (see :func:`oopdrake.bag.lobe_section.sections`); the loads
    are written to the ld_* buffers; returns their count (−1 where the buffers were too
    small)."""
    count = p0.shape[0]
    nj = kinds.shape[0]
    half = 0.5 * big_l
    p0g = np.zeros((nj, 3))
    ng = np.zeros((nj, 3))
    ag = np.zeros((nj, 3))
    lo = np.zeros(nj)
    hi = np.zeros(nj)
    live = np.zeros(nj, dtype=np.bool_)
    cap_marks = 2 + 10 * nj + 64
    marks = np.zeros(cap_marks)
    tags = np.zeros(cap_marks, dtype=np.int64)
    owners = np.zeros(cap_marks, dtype=np.int64)
    kink = np.zeros(4)
    side = np.zeros(3)
    nl = 0
    cap_loads = ld_point.shape[0]
    for k in range(count):
        h = h_all[k]
        pk, nk = p0[k], n[k]
        side[0] = a[1] * nk[2] - a[2] * nk[1]
        side[1] = a[2] * nk[0] - a[0] * nk[2]
        side[2] = a[0] * nk[1] - a[1] * nk[0]
        # The obstacles near this line and their shadows on it.
        for j in range(nj):
            live[j] = False
            c = pos[j]
            # distance from the obstacle's centre to the section's box (line × [0, h])
            dist2 = 0.0
            for i in range(3):
                e0, e1 = pk[i], pk[i] + half * nk[i]
                lo_i = min(e0, e1, e0 + h * a[i], e1 + h * a[i])
                hi_i = max(e0, e1, e0 + h * a[i], e1 + h * a[i])
                q = min(max(c[i], lo_i), hi_i)
                dist2 += (c[i] - q) ** 2
            if dist2 > radius[j] * radius[j]:
                continue
            R = rot[j]
            for i in range(3):
                p0g[j, i] = (pk[0] - c[0]) * R[0, i] + (pk[1] - c[1]) * R[1, i] + (
                    pk[2] - c[2]) * R[2, i]
                ng[j, i] = nk[0] * R[0, i] + nk[1] * R[1, i] + nk[2] * R[2, i]
                ag[j, i] = a[0] * R[0, i] + a[1] * R[1, i] + a[2] * R[2, i]
            lo[j], hi[j] = shadow(kinds[j], prm[j], p0g[j], ng[j], ag[j])
            live[j] = lo[j] < hi[j] and hi[j] > 0.0 and lo[j] < half
        # The marks between which τ is smooth (but for crossovers).
        marks[0], tags[0] = 0.0, -1
        marks[1], tags[1] = half, -1
        m = 2
        for j in range(nj):
            if not live[j]:
                continue
            for e in range(2):
                s_e = lo[j] if e == 0 else hi[j]
                if 0.0 < s_e < half:
                    marks[m], tags[m] = s_e, 2 * j + e
                    m += 1
            for lift in (h, 0.0):
                pl = p0g[j] + lift * ag[j]
                c0, c1 = chord(kinds[j], prm[j], pl, ng[j])
                for s_c in (c0, c1):
                    if (math.isfinite(s_c) and lo[j] < s_c < hi[j] and 0.0 < s_c < half):
                        marks[m], tags[m] = s_c, -1
                        m += 1
            nk_ = kinks(kinds[j], prm[j], p0g[j], ng[j], ag[j], kink)
            for i in range(nk_):
                s_c = kink[i]
                if (math.isfinite(s_c) and lo[j] < s_c < hi[j] and 0.0 < s_c < half):
                    marks[m], tags[m] = s_c, -1
                    m += 1
        _sort_marks(marks, tags, m)
        # Crossovers: bisect where a piece's ends and its middle have different owners.
        for _ in range(3):
            added = 0
            m0 = m
            for i in range(m0 - 1):
                left, right = marks[i], marks[i + 1]
                if right - left <= 4.0 * NUDGE_M:
                    continue
                mid = 0.5 * (left + right)
                _, o_m, p_m, _ = _nearest(mid, live, lo, hi, p0g, ng, ag, kinds, prm, h)
                for end in (left + NUDGE_M, right - NUDGE_M):
                    _, o_e, p_e, _ = _nearest(end, live, lo, hi, p0g, ng, ag, kinds, prm, h)
                    if o_e == o_m and p_e == p_m:
                        continue
                    x0, x1 = end, mid
                    for _ in range(CROSS_ITERATIONS):
                        c = 0.5 * (x0 + x1)
                        _, o_c, p_c, _ = _nearest(c, live, lo, hi, p0g, ng, ag, kinds, prm, h)
                        if o_c == o_m and p_c == p_m:
                            x1 = c
                        else:
                            x0 = c
                    if m < cap_marks:
                        marks[m], tags[m] = 0.5 * (x0 + x1), -1
                        m += 1
                        added += 1
            if added == 0:
                break
            _sort_marks(marks, tags, m)
        for i in range(m - 1):
            if marks[i + 1] - marks[i] > 1e-12:
                owners[i] = _nearest(0.5 * (marks[i] + marks[i + 1]), live, lo, hi, p0g, ng,
                                     ag, kinds, prm, h)[1]
            else:
                owners[i] = CAP
        # The rim: the first s where s + π/4·τ(s) reaches L/2.
        f = half
        lodged = -1
        for i in range(m - 1):
            left, right = marks[i], marks[i + 1]
            if right - left <= 1e-12:
                continue
            mid = 0.5 * (left + right)
            sa, sb = min(left + NUDGE_M, mid), max(right - NUDGE_M, mid)
            fa = sa + 0.25 * math.pi * _tau_owned(owners[i], sa, p0g, ng, ag, kinds, prm, h) - half
            if fa >= -1e-12:
                f = left
                lodged = tags[i] if left > 0.0 else -1
                break
            fb = sb + 0.25 * math.pi * _tau_owned(owners[i], sb, p0g, ng, ag, kinds, prm, h) - half
            if fb >= -1e-12 or sb >= half - 2.0 * NUDGE_M:
                x0, x1, f0, f1 = sa, sb, fa, fb
                side_ = 0
                for _ in range(RIM_ITERATIONS):
                    if min(abs(f0), abs(f1)) < 1e-13:
                        break
                    c = x1 - f1 * (x1 - x0) / (f1 - f0) if f1 != f0 else 0.5 * (x0 + x1)
                    c = min(max(c, x0), x1)
                    fc = c + 0.25 * math.pi * _tau_owned(owners[i], c, p0g, ng, ag, kinds,
                                                         prm, h) - half
                    if fc < 0.0:
                        if side_ == -1:
                            f1 *= 0.5
                        x0, f0, side_ = c, fc, -1
                    else:
                        if side_ == 1:
                            f0 *= 0.5
                        x1, f1, side_ = c, fc, 1
                f = x0 if abs(f0) < abs(f1) else x1
                break
        rim = (4.0 / math.pi) * (half - f)
        # ∫₀^f τ ds and the surface pressure.
        total, dsdh, contact = 0.0, 0.0, 0.0
        for i in range(m - 1):
            left, right = marks[i], min(marks[i + 1], f)
            width = right - left
            if width <= 1e-12:
                continue
            o = owners[i]
            for g in range(xi_s.shape[0]):
                s = left + width * xi_s[g]
                w = width * w_s[g]
                if o == CAP:
                    total += w * h
                    dsdh += w
                    continue
                if o == INSIDE:
                    continue
                d = _depth_j(o, s, p0g, ng, ag, kinds, prm)
                tau = min(d, h)
                total += w * tau
                contact += w
                if not math.isfinite(d) or d <= 0.0:
                    continue
                x = p0g[o] + s * ng[o] + d * ag[o]
                nrm_g, _ = surface(kinds[o], prm[o], x)
                R = rot[o]
                nw = np.zeros(3)
                for r_ in range(3):
                    nw[r_] = R[r_, 0] * nrm_g[0] + R[r_, 1] * nrm_g[1] + R[r_, 2] * nrm_g[2]
                cos = min(_dot(nw, a), -MIN_COSINE)
                if nl >= cap_loads:
                    return -1
                ld_point[nl] = k
                ld_body[nl] = body[o]
                for r_ in range(3):
                    ld_at[nl, r_] = pk[r_] + s * nk[r_] + d * a[r_]
                    ld_vec[nl, r_] = w / cos * nw[r_]
                ld_flank[nl] = False
                nl += 1
        out_s[k] = total + math.pi * rim * rim / 8.0
        out_dsdh[k] = dsdh
        out_contact[k] = contact
        out_flat[k] = f
        # The flanks: at each outline inside (0, f), or where the rim is lodged.
        for i in range(m):
            tag = tags[i]
            if tag < 0:
                continue
            s_e = marks[i]
            at_rim = tag == lodged and s_e == f
            if not (at_rim or (0.0 < s_e < f)):
                continue
            j, e = tag // 2, tag % 2
            step = NUDGE_M if e == 0 else -NUDGE_M
            d_in, _, _, j_in = _nearest(s_e + step, live, lo, hi, p0g, ng, ag, kinds, prm, _INF)
            if j_in != j or not math.isfinite(d_in):
                continue
            d_far = _depth_j(j, s_e + 4.0 * step, p0g, ng, ag, kinds, prm)
            graze = 2.0 * d_in - d_far if math.isfinite(d_far) else d_in
            inside = min(graze, h)
            d_out = _nearest(s_e - step, live, lo, hi, p0g, ng, ag, kinds, prm, _INF)[0]
            outside = min(d_out, h)
            before = outside if e == 0 else inside
            after = inside if e == 0 else outside
            if at_rim:
                after = rim
            jump = before - after
            if jump == 0.0:
                continue
            # The outline's slope across the section, over the strip the line stands for.
            R = rot[j]
            sg = np.zeros(3)
            for i2 in range(3):
                sg[i2] = side[0] * R[0, i2] + side[1] * R[1, i2] + side[2] * R[2, i2]
            mid_cut = 0.5 * (lo[j] + hi[j])
            ends = np.zeros(2)
            for t_, sign in enumerate((1.0, -1.0)):
                l_s, h_s = shadow(kinds[j], prm[j], p0g[j] + sign * 0.5 * strip[k] * sg, ng[j],
                                  ag[j])
                if l_s < h_s:
                    ends[t_] = l_s if e == 0 else h_s
                else:
                    ends[t_] = mid_cut
            slope = (ends[0] - ends[1]) / strip[k]
            if nl >= cap_loads:
                return -1
            ld_point[nl] = k
            ld_body[nl] = body[j]
            for r_ in range(3):
                ld_at[nl, r_] = pk[r_] + (s_e + step) * nk[r_] + d_in * a[r_]
                ld_vec[nl, r_] = jump * (nk[r_] - slope * side[r_])
            ld_flank[nl] = True
            nl += 1
    return nl
