"""Compiled enumeration (numba) of the facets of three planar polygons' hull in R^6: the kernel of
:func:`graspplan.quality.epsilon.polygon_hull.polygon_facets` for compiled support functions.

The same combinations and the same decisions as the numpy enumeration of
:mod:`graspplan.quality.epsilon.polygon_hull` (read its docstring for why no facet is missed): every
hyperplane ``n . x = 1`` through an edge of each polygon, and through a whole polygon, an edge of
another and a vertex of the third, kept where every vertex lies on one side of it. Two things are
done differently, both on the safe side:

* the null spaces come from a Householder QR of the combination's points instead of an SVD, and a
  combination is only used when ``1 / (|R|_F |R^-1|_F)`` (a lower bound on the ratio of its
  smallest to its largest singular value) is above ``SINGULAR``: where the SVD test passes only
  narrowly, this one may refuse, and the caller then runs Qhull;
* a candidate is tested against the two vertices that rejected the last one (neighbouring
  candidates are mostly rejected by the same), then against each polygon's largest and smallest
  ``n . p``, found by climbing from the last candidate's (the neighbouring candidates' extremes are
  at or next to the same vertices): on polygon i ``n . p(t) = A + B cos t + C sin t`` is a
  sinusoid, so its values at the vertices in angle order rise to one largest and fall to one
  smallest, and a vertex above both neighbours is the largest (the numpy path finds the same four
  vertices around the extremes from the sinusoid's phase; its values differ from the vertices' dot
  products by rounding, far below ``ON_PLANE``). From ``CLIMB_FROM`` vertices on, a facet then
  costs a few vertices a polygon where it cost all of them (the verdict the same: a rejection names
  two vertices on either side, and a facet's every vertex is on one side, so its extremes are; on a
  polygon whose sinusoid is flat to rounding a climb may stop short of the true extreme, which can
  only accept a hyperplane within rounding of a facet: the minimum distance only lowered).

About 10 times faster than the numpy enumeration on the bracket's 33-36 points
(benchmarks/bench_bracket.py --hulls), because the numpy one is many small batched calls.
"""

from __future__ import annotations

import numba
import numpy as np

from ...kernel_codes import ENUMERATED, FALLBACK  # status codes of enumerate_facets

__all__ = ["enumerate_facets", "FALLBACK", "ENUMERATED"]

#: from this many vertices on, a candidate's extremes are climbed to (:func:`_keep`); below, every
#: vertex is scanned (:func:`_scan`), which is faster there (the two break even at 84-96 vertices;
#: the climb takes 0.73 of the scan's time at 144, benchmarks/bench_enumeration.py)
CLIMB_FROM = 96


@numba.njit(cache=True, error_model="numpy")
def _qr_null(rows, singular, n0, null):
    """For ``rows`` (r, 6) linearly independent: ``n0`` (6,) the minimum-norm solution of
    ``rows @ n0 = 1`` and ``null`` (6, 6 - r) an orthonormal basis of the rest. False when the
    rows are not safely independent (``1 / (|R|_F |R^-1|_F) <= singular``)."""
    r = rows.shape[0]
    A = rows.T.copy()  # (6, r)
    Q = np.eye(6)
    v = np.empty(6)
    for j in range(r):
        norm = 0.0
        for i in range(j, 6):
            norm += A[i, j] * A[i, j]
        norm = np.sqrt(norm)
        if norm == 0.0:
            return False
        alpha = -norm if A[j, j] > 0.0 else norm
        size = 0.0
        for i in range(j, 6):
            v[i] = A[i, j]
        v[j] -= alpha
        for i in range(j, 6):
            size += v[i] * v[i]
        if size == 0.0:
            continue
        for c in range(j, r):
            s = 0.0
            for i in range(j, 6):
                s += v[i] * A[i, c]
            s *= 2.0 / size
            for i in range(j, 6):
                A[i, c] -= s * v[i]
        for row in range(6):
            s = 0.0
            for i in range(j, 6):
                s += Q[row, i] * v[i]
            s *= 2.0 / size
            for i in range(j, 6):
                Q[row, i] -= s * v[i]
    # R = A[:r, :r] (upper triangular); its inverse by back substitution
    inverse = np.zeros((r, r))
    for c in range(r):
        for i in range(c, -1, -1):
            s = 1.0 if i == c else 0.0
            for l in range(i + 1, c + 1):
                s -= A[i, l] * inverse[l, c]
            if A[i, i] == 0.0:
                return False
            inverse[i, c] = s / A[i, i]
    frobenius, inverse_frobenius = 0.0, 0.0
    for i in range(r):
        for c in range(i, r):
            frobenius += A[i, c] * A[i, c]
            inverse_frobenius += inverse[i, c] * inverse[i, c]
    if not 1.0 / np.sqrt(frobenius * inverse_frobenius) > singular:
        return False
    # rows = R^T Q1^T: rows @ n0 = 1 with n0 = Q1 z, R^T z = 1
    z = np.empty(r)
    for i in range(r):
        s = 1.0
        for l in range(i):
            s -= A[l, i] * z[l]
        z[i] = s / A[i, i]
    for row in range(6):
        s = 0.0
        for i in range(r):
            s += Q[row, i] * z[i]
        n0[row] = s
        for i in range(6 - r):
            null[row, i] = Q[row, r + i]
    return True


@numba.njit(cache=True, error_model="numpy", inline="always")
def _length(normal):
    """``|normal|``, or -1 when a component is not finite."""
    length = 0.0
    for i in range(6):
        if not np.isfinite(normal[i]):
            return -1.0
        length += normal[i] * normal[i]
    return np.sqrt(length)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _written(normal, length, highest, lowest, tolerance, out, count):
    """A candidate no vertex pair rejected: its equation appended to ``out`` with the origin's side
    inward (every vertex at most 1 + tolerance), or outward (every vertex at least 1 - tolerance:
    the origin beyond the facet, outside the hull); the new count."""
    if highest <= 1.0 + tolerance:  # the origin on the hull's side
        for i in range(6):
            out[count, i] = normal[i] / length
        out[count, 6] = -1.0 / length
        return count + 1
    if lowest >= 1.0 - tolerance:  # the origin beyond the facet (outside the hull)
        for i in range(6):
            out[count, i] = -normal[i] / length
        out[count, 6] = 1.0 / length
        return count + 1
    return count


@numba.njit(cache=True, error_model="numpy", inline="always")
def _tracked(s, p, highest, beyond, lowest, before):
    """The largest and smallest values so far and their vertices, with vertex ``p``'s value ``s``."""
    if s > highest:
        highest, beyond = s, p
    if s < lowest:
        lowest, before = s, p
    return highest, beyond, lowest, before


@numba.njit(cache=True, error_model="numpy")
def _scan(normal, points, reach, out, count, witnesses):
    """Append ``normal``'s facet equation to ``out`` when every point is on one side of
    ``normal . x = 1`` (within ``reach`` times its length), every vertex tested (fewer than
    ``CLIMB_FROM``); returns the new count, or -1 when the normal is not finite. ``witnesses``
    (2,): the last points found beyond and before a rejected candidate's hyperplane, tried first
    (neighbouring candidates are mostly rejected by the same points), then updated."""
    length = _length(normal)
    if length < 0.0:
        return -1
    tolerance = reach * length
    highest, lowest = -np.inf, np.inf
    beyond, before = witnesses[0], witnesses[1]
    for step in range(points.shape[0] + 2):
        p = witnesses[step] if step < 2 else step - 2
        s = 0.0
        for i in range(6):
            s += normal[i] * points[p, i]
        highest, beyond, lowest, before = _tracked(s, p, highest, beyond, lowest, before)
        if highest > 1.0 + tolerance and lowest < 1.0 - tolerance:
            witnesses[0], witnesses[1] = beyond, before
            return count  # points on both sides: not a facet
    return _written(normal, length, highest, lowest, tolerance, out, count)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _value(normal, points, p):
    s = 0.0
    for i in range(6):
        s += normal[i] * points[p, i]
    return s


@numba.njit(cache=True, error_model="numpy", inline="always")
def _climb(normal, points, first, stop, start, sign):
    """The vertex of the closed polygon ``points[first:stop]`` (in angle order) with the largest
    ``sign * normal . p``, and that ``normal . p``: from ``start``, to the next vertex either way
    while it is larger (the values along the polygon are a sampled sinusoid: one rise, one fall)."""
    count = stop - first
    q = start
    best = sign * _value(normal, points, q)
    for direction in (1, count - 1):
        while True:
            other = first + (q - first + direction) % count
            value = sign * _value(normal, points, other)
            if not value > best:
                break
            q, best = other, value
    return q, sign * best


@numba.njit(cache=True, error_model="numpy", inline="always")
def _keep(normal, points, reach, out, count, witnesses, starts, warm):
    """Append ``normal``'s facet equation to ``out`` when every point is on one side of
    ``normal . x = 1`` (within ``reach`` times its length); returns the new count, or -1 when
    the normal is not finite. ``witnesses`` (2,): the last points found beyond and before a
    rejected candidate's hyperplane, tried first (neighbouring candidates are mostly rejected by
    the same points), then updated; ``warm`` (3, 2): each polygon's (``starts``) vertices of the
    largest and smallest ``normal . p`` for the last candidate, where :func:`_climb` starts, then
    updated."""
    length = _length(normal)
    if length < 0.0:
        return -1
    tolerance = reach * length
    highest, lowest = -np.inf, np.inf
    beyond, before = witnesses[0], witnesses[1]
    for step in range(2):
        p = witnesses[step]
        highest, beyond, lowest, before = _tracked(_value(normal, points, p), p, highest, beyond, lowest, before)
    if highest > 1.0 + tolerance and lowest < 1.0 - tolerance:
        return count  # points on both sides: not a facet (the witnesses stay)
    for polygon in range(3):
        first, stop = starts[polygon], starts[polygon + 1]
        for extreme in range(2):
            q, s = _climb(normal, points, first, stop, warm[polygon, extreme], 1.0 - 2.0 * extreme)
            warm[polygon, extreme] = q
            highest, beyond, lowest, before = _tracked(s, q, highest, beyond, lowest, before)
            if highest > 1.0 + tolerance and lowest < 1.0 - tolerance:
                witnesses[0], witnesses[1] = beyond, before
                return count  # points on both sides: not a facet
    return _written(normal, length, highest, lowest, tolerance, out, count)


@numba.njit(cache=True, error_model="numpy")
def enumerate_facets(points, starts, on_plane, singular):
    """The facet equations ``(n, offset)`` (f, 7) of ``conv(P_0 ∪ P_1 ∪ P_2)`` found among the
    (2, 2, 2) and (3, 2, 1) combinations, ``P_i = points[starts[i]:starts[i + 1]]`` in angle order
    (a closed polygon each, at least 3 vertices); and a status, ``FALLBACK`` when some
    combination is not safely independent or a hyperplane is not finite (then the caller runs
    Qhull). The (3, 3, 0) hyperplanes through the origin are the caller's."""
    m = np.array([starts[1] - starts[0], starts[2] - starts[1], starts[3] - starts[2]])
    reach = 0.0
    for p in range(points.shape[0]):
        s = 0.0
        for i in range(6):
            s += points[p, i] * points[p, i]
        reach = max(reach, s)
    reach = on_plane * np.sqrt(reach)
    total = m[0] * m[1] * m[2]
    for w in range(3):
        for a in range(3):
            for b in range(3):
                if w != a and w != b and a != b:
                    total += m[a] * m[b]
    out = np.empty((total, 7))
    count = 0
    n0 = np.empty(6)
    null2 = np.empty((6, 2))
    null1 = np.empty((6, 1))
    rows4 = np.empty((4, 6))
    rows5 = np.empty((5, 6))
    normal = np.empty(6)
    witnesses = np.zeros(2, dtype=np.int64)
    climb = points.shape[0] >= CLIMB_FROM
    warm = np.empty((3, 2), dtype=np.int64)
    rest = np.empty((m[2], 4))
    for polygon in range(3):
        warm[polygon, 0] = warm[polygon, 1] = starts[polygon]
    # (2, 2, 2): an edge of each polygon
    s0, s1, s2 = starts[0], starts[1], starts[2]
    for e0 in range(m[0]):
        for e1 in range(m[1]):
            for i in range(6):
                rows4[0, i] = points[s0 + e0, i]
                rows4[1, i] = points[s0 + (e0 + 1) % m[0], i]
                rows4[2, i] = points[s1 + e1, i]
                rows4[3, i] = points[s1 + (e1 + 1) % m[1], i]
            if not _qr_null(rows4, singular, n0, null2):
                return out[:0], FALLBACK
            for v in range(m[2]):  # what the null part must add at each vertex of P_2, and its parts
                a, b0, b1 = 1.0, 0.0, 0.0
                for i in range(6):
                    a -= n0[i] * points[s2 + v, i]
                    b0 += points[s2 + v, i] * null2[i, 0]
                    b1 += points[s2 + v, i] * null2[i, 1]
                rest[v, 0], rest[v, 1], rest[v, 2], rest[v, 3] = a, b0, b1, np.sqrt(b0 * b0 + b1 * b1)
            for e2 in range(m[2]):
                j, k = e2, (e2 + 1) % m[2]
                aj, bj0, bj1 = rest[j, 0], rest[j, 1], rest[j, 2]
                ak, bk0, bk1 = rest[k, 0], rest[k, 1], rest[k, 2]
                det = bj0 * bk1 - bj1 * bk0
                size = rest[j, 3] * rest[k, 3]
                if not abs(det) > singular * size:
                    return out[:0], FALLBACK
                c0 = (aj * bk1 - ak * bj1) / det
                c1 = (bj0 * ak - bk0 * aj) / det
                for i in range(6):
                    normal[i] = n0[i] + null2[i, 0] * c0 + null2[i, 1] * c1
                if climb:
                    count = _keep(normal, points, reach, out, count, witnesses, starts, warm)
                else:
                    count = _scan(normal, points, reach, out, count, witnesses)
                if count < 0:
                    return out[:0], FALLBACK
    # (3, 2, 1): a whole polygon (three vertices spread around it), an edge, a vertex
    for w in range(3):
        corners = (starts[w], starts[w] + m[w] // 3, starts[w] + (2 * m[w]) // 3)
        for a in range(3):
            for b in range(3):
                if w == a or w == b or a == b:
                    continue
                for ea in range(m[a]):
                    for i in range(6):
                        rows5[0, i] = points[corners[0], i]
                        rows5[1, i] = points[corners[1], i]
                        rows5[2, i] = points[corners[2], i]
                        rows5[3, i] = points[starts[a] + ea, i]
                        rows5[4, i] = points[starts[a] + (ea + 1) % m[a], i]
                    if not _qr_null(rows5, singular, n0, null1):
                        return out[:0], FALLBACK
                    for vb in range(m[b]):
                        p = starts[b] + vb
                        offset, along, size = 1.0, 0.0, 0.0
                        for i in range(6):
                            offset -= n0[i] * points[p, i]
                            along += null1[i, 0] * points[p, i]
                            size += points[p, i] * points[p, i]
                        if not abs(along) > singular * np.sqrt(size):
                            return out[:0], FALLBACK
                        for i in range(6):
                            normal[i] = n0[i] + (offset / along) * null1[i, 0]
                        if climb:
                            count = _keep(normal, points, reach, out, count, witnesses, starts, warm)
                        else:
                            count = _scan(normal, points, reach, out, count, witnesses)
                        if count < 0:
                            return out[:0], FALLBACK
    return out[:count], ENUMERATED
