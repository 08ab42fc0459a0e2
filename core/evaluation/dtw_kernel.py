"""Compiled kernels of the recognizer (numba): frame cost, DTW with early abandoning, lower bounds.

The frame cost is the one of :func:`core.evaluation.recognizer.frame_costs`
(the numpy reference); clips are stored as rows of flat feature arrays
(``g`` closeness (F, 3), ``a``/``b`` key points (F, 3)
int, ``s`` finger DOF (F, 50), ``o`` directions (F, 12)) with ``start`` and
``length`` per clip, so a library of any size is a few flat arrays.

Search of the two nearest templates for one query (:func:`nearest_two`),
exact, in the spirit of the UCR suite (Rakthanmanon et al. 2012):

1. for every template, the envelope bound of all query frames against the
   template's per-dimension [min, max] range (every frame of one clip costs at
   least its distance to the other clip's range, the place term dropped; the
   accumulated DTW cost visits every row and every column, so the sum of row
   minima is a lower bound), computed for all templates at once without
   visiting the frames per template (:func:`row_envelope_bounds`: per
   dimension, sorted query values and prefix sums merged with the templates'
   sorted range ends);
2. templates in increasing order of that bound; stop as soon as the bound
   exceeds the second-best exact cost found;
3. the same envelope bound the other way (the template's frames against the
   query's range, :func:`column_bound`); the row and column bounds from the
   closeness and the hand shapes projected on the signs of the difference of
   the two mean shapes (:func:`projection_bounds`); then a lower-bound DTW
   (:func:`dtw_lower`: every term of the frame cost exact but the hand shape,
   taken on those projections, which the variants of a word -- the same shape
   offset by a constant -- cannot escape; a quarter of the cost of a cell);
   then the exact DTW.  Both DTWs are abandoned as soon as the cheapest cell
   of a row plus the row bounds of the rows still to come exceeds the
   second-best cost (costs are non-negative, so the final cost cannot be
   lower).

Nothing is approximated: the result is the brute-force minimum.
"""

from __future__ import annotations

import numpy as np

from .. import numba_setup  # noqa: F401  (settles numba's cache folder before numba loads)
from numba import njit  # noqa: E402

INF = np.inf
#: bounds are compared with this much to spare, so rounding never prunes a tie
SLACK = 1e-12


@njit(cache=True, nogil=True)
def frame_cost(g1, a1, b1, s1, o1, i, g2, a2, b2, s2, o2, j, place, w):
    """Cost of frame i of clip 1 against frame j of clip 2; ``w`` = (W_PAIR, W_SHAPE, W_ORIENT)."""
    c = 0.0
    for k in range(3):
        c += abs(g1[i, k] - g2[j, k])
        near = min(1.0 - g1[i, k], 1.0 - g2[j, k])
        c += w[0] * near * 0.5 * (place[a1[i, k], a2[j, k]] + place[b1[i, k], b2[j, k]])
    s = 0.0
    ns = s1.shape[1]
    for d in range(ns):
        s += abs(s1[i, d] - s2[j, d])
    dot = 0.0
    for d in range(12):
        dot += o1[i, d] * o2[j, d]
    return c + w[1] * s / ns + w[2] * (1.0 - dot / 4.0)


@njit(cache=True, nogil=True)
def dtw_pair(g1, a1, b1, s1, o1, i0, n, g2, a2, b2, s2, o2, j0, m, place, w, limit, rest):
    """DTW cost / (n + m) of rows i0..i0+n of clip 1 against rows j0..j0+m of clip 2; inf once above ``limit``.

    ``rest[i]`` (n + 1,): a lower bound of what rows i.. still add to any
    path (zeros when unknown); the DTW is abandoned as soon as the cheapest
    cell of row i plus ``rest[i + 1]`` exceeds the limit.
    """
    prev = np.full(m + 1, INF)
    cur = np.full(m + 1, INF)
    prev[0] = 0.0
    bound = limit * (n + m)
    for i in range(1, n + 1):
        cur[0] = INF
        low = INF
        for j in range(1, m + 1):
            best = min(prev[j - 1], prev[j], cur[j - 1])
            v = best + frame_cost(g1, a1, b1, s1, o1, i0 + i - 1, g2, a2, b2, s2, o2, j0 + j - 1,
                                  place, w)
            cur[j] = v
            low = min(low, v)
        if low + rest[i] > bound:
            return INF
        prev, cur = cur, prev
    return prev[m] / (n + m)


@njit(cache=True, nogil=True)
def envelope_bound(g, s, o, rows, lo_g, hi_g, lo_s, hi_s, lo_o, hi_o, w):
    """Sum over ``rows`` of each frame's cost lower bound against an envelope (place term dropped)."""
    return row_bounds(g, s, o, rows, lo_g, hi_g, lo_s, hi_s, lo_o, hi_o, w).sum()


@njit(cache=True, nogil=True)
def row_bounds(g, s, o, rows, lo_g, hi_g, lo_s, hi_s, lo_o, hi_o, w):
    """Per row of ``rows``: the frame's cost lower bound against an envelope (place term dropped)."""
    out = np.empty(rows.shape[0])
    ns = s.shape[1]
    for r in range(rows.shape[0]):
        i = rows[r]
        c = 0.0
        for k in range(3):
            x = g[i, k]
            c += max(lo_g[k] - x, 0.0) + max(x - hi_g[k], 0.0)
        t = 0.0
        for d in range(ns):
            x = s[i, d]
            t += max(lo_s[d] - x, 0.0) + max(x - hi_s[d], 0.0)
        c += w[1] * t / ns
        q = 0.0
        for d in range(12):
            x = o[i, d]
            e = max(lo_o[d] - x, 0.0) + max(x - hi_o[d], 0.0)
            q += e * e
        out[r] = c + w[2] * q / 8.0      # 1 - x.y/4 = |x - y|^2 / 8 for four unit vectors
    return out


@njit(cache=True, nogil=True)
def column_bound(g, s, o, j0, m, lo_g, hi_g, lo_s, hi_s, lo_o, hi_o, tenv_t, w):
    """:func:`envelope_bound` of rows j0..j0+m (a template) against an envelope (the query's),
    skipping the dimensions where the envelope covers the template's own range
    ``tenv_t`` (its :func:`envelopes` row: they add nothing)."""
    tlg, thg, tls, ths, tlo, tho = tenv_t
    c = 0.0
    for k in range(3):
        if lo_g[k] > tlg[k] or hi_g[k] < thg[k]:
            for j in range(j0, j0 + m):
                x = g[j, k]
                c += max(lo_g[k] - x, 0.0) + max(x - hi_g[k], 0.0)
    ns = s.shape[1]
    t = 0.0
    for d in range(ns):
        if lo_s[d] > tls[d] or hi_s[d] < ths[d]:
            for j in range(j0, j0 + m):
                x = s[j, d]
                t += max(lo_s[d] - x, 0.0) + max(x - hi_s[d], 0.0)
    q = 0.0
    for d in range(12):
        if lo_o[d] > tlo[d] or hi_o[d] < tho[d]:
            for j in range(j0, j0 + m):
                x = o[j, d]
                e = max(lo_o[d] - x, 0.0) + max(x - hi_o[d], 0.0)
                q += e * e
    return c + w[1] * t / ns + w[2] * q / 8.0


@njit(cache=True, nogil=True)
def envelopes(g, s, o, start, length):
    """Per-clip [min, max] of closeness, finger DOF and directions over its frames."""
    T = start.shape[0]
    lg, hg = np.empty((T, 3)), np.empty((T, 3))
    ls, hs = np.empty((T, s.shape[1])), np.empty((T, s.shape[1]))
    lo, ho = np.empty((T, 12)), np.empty((T, 12))
    for t in range(T):
        a, b = start[t], start[t] + length[t]
        for k in range(3):
            lg[t, k], hg[t, k] = g[a:b, k].min(), g[a:b, k].max()
        for d in range(s.shape[1]):
            ls[t, d], hs[t, d] = s[a:b, d].min(), s[a:b, d].max()
        for d in range(12):
            lo[t, d], ho[t, d] = o[a:b, d].min(), o[a:b, d].max()
    return lg, hg, ls, hs, lo, ho


def sorted_ends(env):
    """The templates' envelope ends per dimension in increasing order, for :func:`row_envelope_bounds`.

    ``env``: :func:`envelopes` of the templates.  Returns ``(lo (D, T), lo's template
    indices (D, T), hi (D, T), hi's indices)``, D = 3 + 50 + 12 dimensions in the order
    closeness, finger DOF, directions.
    """
    lg, hg, ls, hs, lo, ho = env
    out = []
    for ends in (np.concatenate([lg, ls, lo], axis=1), np.concatenate([hg, hs, ho], axis=1)):
        idx = np.argsort(ends, axis=0, kind="stable").T.copy()
        out += [np.ascontiguousarray(np.take_along_axis(ends, idx.T, axis=0).T), idx]
    return tuple(out)


@njit(cache=True, nogil=True)
def _prefix(v, p1, p2):
    """Sort ``v`` in place; ``p1``, ``p2`` (len + 1): prefix sums of the sorted values and their squares."""
    v.sort()
    for i in range(v.shape[0]):
        p1[i + 1] = p1[i] + v[i]
        p2[i + 1] = p2[i] + v[i] * v[i]


@njit(cache=True, nogil=True)
def row_envelope_bounds(g, s, o, i0, n, ends, w):
    """(T,) for every template: the sum over all n query rows (i0..i0+n) of :func:`row_bounds`
    against the template's envelope, without visiting the rows per template.

    Every dimension's part of a row bound is ``max(lo - x, 0)`` plus ``max(x - hi, 0)``
    (squared for the directions), so its sum over the rows is a function of the sorted
    query values and their prefix sums, evaluated at every template's ``lo`` and ``hi``
    by one merge with the templates' sorted ends (:func:`sorted_ends`): O(D (n + T))
    instead of O(D n T).  Equal to the row-by-row sum up to rounding (~1e-15).
    """
    lo_v, lo_t, hi_v, hi_t = ends
    D, T = lo_v.shape
    ns = s.shape[1]
    acc = np.zeros(T)
    v, p1, p2 = np.empty(n), np.zeros(n + 1), np.zeros(n + 1)
    for d in range(D):
        for i in range(n):
            v[i] = g[i0 + i, d] if d < 3 else (s[i0 + i, d - 3] if d < 3 + ns else o[i0 + i, d - 3 - ns])
        _prefix(v, p1, p2)
        wd = 1.0 if d < 3 else (w[1] / ns if d < 3 + ns else w[2] / 8.0)
        sq = d >= 3 + ns
        k = 0
        for r in range(T):                 # templates by increasing lo: k = #(x < lo)
            x = lo_v[d, r]
            while k < n and v[k] < x:
                k += 1
            b = k * x * x - 2.0 * x * p1[k] + p2[k] if sq else k * x - p1[k]
            acc[lo_t[d, r]] += wd * max(b, 0.0)
        k = 0
        for r in range(T):                 # templates by increasing hi: k = #(x <= hi)
            x = hi_v[d, r]
            while k < n and v[k] <= x:
                k += 1
            m = n - k
            b = (p2[n] - p2[k]) - 2.0 * x * (p1[n] - p1[k]) + m * x * x if sq else (p1[n] - p1[k]) - m * x
            acc[hi_t[d, r]] += wd * max(b, 0.0)
    return acc


def means(g, s, o, start, length) -> np.ndarray:
    """(T, D) every clip's mean of closeness, finger DOF and directions over its frames."""
    x = np.concatenate([g, s, o], axis=1)
    return np.add.reduceat(x, start, axis=0) / length[:, None]


@njit(cache=True, nogil=True)
def mean_column_bounds(tmean, tlen, qlg, qhg, qls, qhs, qlo, qho, w):
    """(T,) a lower bound of :func:`column_bound` for every template from its mean frame alone:
    each dimension's term is convex in the frame, so its sum over the template's m frames is at
    least m times its value at their mean (Jensen)."""
    T, D = tmean.shape
    ns = qls.shape[0]
    out = np.empty(T)
    for t in range(T):
        c, q, r = 0.0, 0.0, 0.0
        for d in range(D):
            x = tmean[t, d]
            if d < 3:
                c += max(qlg[d] - x, 0.0) + max(x - qhg[d], 0.0)
            elif d < 3 + ns:
                q += max(qls[d - 3] - x, 0.0) + max(x - qhs[d - 3], 0.0)
            else:
                e = max(qlo[d - 3 - ns] - x, 0.0) + max(x - qho[d - 3 - ns], 0.0)
                r += e * e
        out[t] = tlen[t] * (c + w[1] * q / ns + w[2] * r / 8.0)
    return out


@njit(cache=True, nogil=True)
def shape_projections(s1, i0, n, s2, j0, m):
    """Both clips' finger DOF projected on u, the signs (+1/-1 per DOF) of the difference
    of their mean hand shapes: ``(px (n,), pt (m,))``.

    |u . (s_i - s_j)| <= |s_i - s_j|_1 for any such u, with equality where one
    shape differs from the other by an offset of constant sign (a variant of a
    word), so the frame cost with the shape term taken on the projections is a
    lower bound of the true cost (:func:`lower_cost`).
    """
    ns = s1.shape[1]
    px, pt = np.zeros(n), np.zeros(m)
    for d in range(ns):
        a = 0.0
        for j in range(m):
            a += s2[j0 + j, d]
        b = 0.0
        for i in range(n):
            b += s1[i0 + i, d]
        u = 1.0 if a / m >= b / n else -1.0
        for i in range(n):
            px[i] += u * s1[i0 + i, d]
        for j in range(m):
            pt[j] += u * s2[j0 + j, d]
    return px, pt


@njit(cache=True, nogil=True)
def lower_cost(g1, a1, b1, o1, i, pxi, g2, a2, b2, o2, j, ptj, place, w, ns):
    """:func:`frame_cost` of frame i against frame j with the shape term |s_i - s_j|_1
    replaced by |pxi - ptj|, their projections (never larger)."""
    c = 0.0
    for k in range(3):
        c += abs(g1[i, k] - g2[j, k])
        near = min(1.0 - g1[i, k], 1.0 - g2[j, k])
        c += w[0] * near * 0.5 * (place[a1[i, k], a2[j, k]] + place[b1[i, k], b2[j, k]])
    dot = 0.0
    for d in range(12):
        dot += o1[i, d] * o2[j, d]
    return c + w[1] * abs(pxi - ptj) / ns + w[2] * (1.0 - dot / 4.0)


@njit(cache=True, nogil=True)
def dtw_lower(g1, a1, b1, o1, i0, n, px, g2, a2, b2, o2, j0, m, pt, place, w, ns, limit, rest):
    """A lower bound of :func:`dtw_pair`'s cost: the same DTW over :func:`lower_cost`
    (every cell at most the true one, so the best path is too); inf once the true cost is
    known to exceed ``limit``: the cheapest cell of row i plus ``rest[i + 1]``, lower
    bounds of the true cost of the rows still to come, above it (as :func:`dtw_pair`);
    ``px``, ``pt`` from :func:`shape_projections`, ``ns`` finger DOF per frame."""
    prev = np.full(m + 1, INF)
    cur = np.full(m + 1, INF)
    prev[0] = 0.0
    bound = limit * (n + m)
    for i in range(1, n + 1):
        cur[0] = INF
        low = INF
        for j in range(1, m + 1):
            best = min(prev[j - 1], prev[j], cur[j - 1])
            v = best + lower_cost(g1, a1, b1, o1, i0 + i - 1, px[i - 1], g2, a2, b2, o2, j0 + j - 1,
                                  pt[j - 1], place, w, ns)
            cur[j] = v
            low = min(low, v)
        if low + rest[i] > bound:
            return INF
        prev, cur = cur, prev
    return prev[m] / (n + m)


@njit(cache=True, nogil=True)
def projection_bounds(g1, i0, n, px, g2, j0, m, pt, w, ns, rb):
    """Row and column lower bounds of the frame costs from closeness and the projected
    hand shapes only (cheaper than :func:`lower_cost`); rows at least ``rb``'s.
    Returns (row bounds (n,), sum of the column bounds)."""
    rows = np.full(n, INF)
    cols = np.full(m, INF)
    k = w[1] / ns
    for i in range(n):
        for j in range(m):
            c = k * abs(px[i] - pt[j])
            for q in range(3):
                c += abs(g1[i0 + i, q] - g2[j0 + j, q])
            rows[i] = min(rows[i], c)
            cols[j] = min(cols[j], c)
    for i in range(n):
        rows[i] = max(rows[i], rb[i])
    return rows, cols.sum()


@njit(cache=True, nogil=True)
def nearest_two(X, xs, xn, xenv, T, tstart, tlen, tenv, ends, tmean, place, w):
    """Exact (best, best index, second, second index, number of DTWs) of query rows xs..xs+xn against all templates.

    ``X`` / ``T``: tuples (g, a, b, s, o) of flat arrays; ``xenv`` / ``tenv``:
    the query's envelope and the templates' (see :func:`envelopes`); ``ends``:
    :func:`sorted_ends` of ``tenv``; ``tmean``: :func:`means` of the templates.
    """
    g1, a1, b1, s1, o1 = X
    g2, a2, b2, s2, o2 = T
    lg, hg, ls, hs, lo, ho = tenv
    qlg, qhg, qls, qhs, qlo, qho = xenv
    first = np.maximum(row_envelope_bounds(g1, s1, o1, xs, xn, ends, w),
                       mean_column_bounds(tmean, tlen, qlg[0], qhg[0], qls[0], qhs[0], qlo[0], qho[0], w)
                       ) / (xn + tlen)
    order = np.argsort(first, kind="mergesort")
    c1, k1, c2, k2 = INF, -1, INF, -1
    all_rows = np.arange(xs, xs + xn)
    rest = np.zeros(xn + 1)
    n_dtw = 0
    for t in order:
        if first[t] - SLACK > c2:
            break
        m = tlen[t]
        col = column_bound(g2, s2, o2, tstart[t], m, qlg[0], qhg[0], qls[0], qhs[0], qlo[0], qho[0],
                           (lg[t], hg[t], ls[t], hs[t], lo[t], ho[t]), w) / (xn + m)
        if col - SLACK > c2:
            continue
        rb = row_bounds(g1, s1, o1, all_rows, lg[t], hg[t], ls[t], hs[t], lo[t], ho[t], w)
        px, pt = shape_projections(s1, xs, xn, s2, tstart[t], m)
        rb, cb = projection_bounds(g1, xs, xn, px, g2, tstart[t], m, pt, w, s1.shape[1], rb)
        if max(rb.sum(), cb) / (xn + m) - SLACK > c2:
            continue
        rest[xn] = 0.0
        for i in range(xn - 1, -1, -1):
            rest[i] = rest[i + 1] + rb[i]
        if dtw_lower(g1, a1, b1, o1, xs, xn, px, g2, a2, b2, o2, tstart[t], m, pt, place, w, s1.shape[1],
                     c2 + SLACK, rest) - SLACK > c2:
            continue
        n_dtw += 1
        c = dtw_pair(g1, a1, b1, s1, o1, xs, xn, g2, a2, b2, s2, o2, tstart[t], m, place, w, c2, rest)
        if c < c1 or (c == c1 and t < k1):
            c2, k2 = c1, k1
            c1, k1 = c, t
        elif c < c2 or (c == c2 and t < k2):
            c2, k2 = c, t
    return c1, k1, c2, k2, n_dtw


@njit(cache=True, nogil=True)
def all_costs(X, xs, xn, T, tstart, tlen, place, w):
    """(len(tstart),) exact DTW cost of the query against every template (no pruning)."""
    g1, a1, b1, s1, o1 = X
    g2, a2, b2, s2, o2 = T
    out = np.empty(tstart.shape[0])
    for t in range(tstart.shape[0]):
        out[t] = dtw_pair(g1, a1, b1, s1, o1, xs, xn, g2, a2, b2, s2, o2, tstart[t], tlen[t],
                          place, w, INF, np.zeros(xn + 1))
    return out
