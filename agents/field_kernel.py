"""A compiled shortest-path solver for the geodesic distance fields (numba, optional).

:class:`agents.geodesic.GeodesicField` solves one single-source shortest-path problem
per goal on the same implicit grid graph (every node linked to its 16 or 32 neighbour
offsets, link weight ``spacing * |offset|`` times ``blocked_factor`` into a blocked
node, no link from a blocked node to a free one). Without numba that is one
``scipy.sparse.csgraph.dijkstra`` call on an explicit sparse matrix; with numba it is
:data:`compiled_fields`, a label-setting Dijkstra with a bucket queue (Dinitz's rule):
with buckets as wide as the smallest link weight (``spacing``), every node in the
lowest non-empty bucket already has its final distance, so a bucket is settled in any
order with O(1) queue operations instead of a heap's O(log N). Both compute each
node's distance as ``min over links (final distance of the tail + weight)``, the same
float64 sums, so they give identical fields (a test compares them bit for bit). The
compiled solver reads the grid implicitly (no sparse matrix), writes the residual
``F - ||node - goal||`` directly and runs goals in parallel threads (numba's
``prange``, one goal per chunk). A relaxation reads a node's bucket slot only once its
distance would shorten (a settled node never shortens: it is skipped there).

The kernels are module-level functions, not closures of a loader: numba keys its disk
cache on a hash of a function's closure variables, and a closure holding another
dispatcher hashes differently in every process, so the closure kernel of the first
release was recompiled (about 2 s) at the first field build of every run.

:data:`compiled_bilinear` is the fields' reader: the bilinear residual read of
``GeodesicField`` lookups as one loop (the numpy reader is ~15 array calls, ~30 us per
call on a (25, 6) population against ~3 us compiled), with the numpy reader's
operations in the same order, so the same values (a test compares them).

Install with ``pip install -e ".[fast]"``; ``ABC_ENV_NO_NUMBA=1`` selects scipy.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from abc_env.kernels import import_numba

__all__ = ["compiled_bilinear", "compiled_fields"]


_numba = import_numba()
compiled_fields: Callable[..., np.ndarray] | None = None
"""The compiled field solver, or None when numba is missing or ``ABC_ENV_NO_NUMBA`` is set."""
compiled_bilinear: Callable[..., np.ndarray] | None = None
"""The compiled residual reader of :class:`agents.geodesic.GeodesicField` lookups, or None."""

if _numba is not None:

    @_numba.njit(cache=True, fastmath=False)
    def _links(di, dj, weights, blocked_factor, width, nx):
        # Per link k: flat index offset, weight into a free and into a blocked node; the
        # bucket ring length (buckets ahead any relaxation can reach) and the longest
        # offset (nodes nearer the border than that need bounds tests).
        links = len(weights)
        top = 0.0
        for k in range(links):
            top = max(top, weights[k] * blocked_factor)
        ring = int(top * (1.0 / width)) + 3
        reach = 0
        step = np.empty(links, dtype=np.int64)
        into_free = np.empty(links)
        into_blocked = np.empty(links)
        for k in range(links):
            reach = max(reach, abs(di[k]), abs(dj[k]))
            step[k] = di[k] * nx + dj[k]
            into_free[k] = weights[k] * 1.0
            into_blocked[k] = weights[k] * blocked_factor
        return step, into_free, into_blocked, ring, reach

    @_numba.njit(cache=True, fastmath=False)
    def _enqueue(sources, source_distances, distance, inverse, head, before, after, slot):
        # The sources' distances (the least per node), each source in its bucket once.
        # Returns the first bucket and the number of queued nodes.
        ring = len(head)
        for s in range(len(sources)):
            node = sources[s]
            if source_distances[s] < distance[node]:
                distance[node] = source_distances[s]
        first = 2**62
        queued = 0
        for s in range(len(sources)):
            node = sources[s]
            if slot[node] >= 0:
                continue
            bucket = int(distance[node] * inverse)
            first = min(first, bucket)
            b = bucket % ring
            before[node] = -1
            after[node] = head[b]
            if head[b] >= 0:
                before[head[b]] = node
            head[b] = node
            slot[node] = b
            queued += 1
        return first, queued

    @_numba.njit(cache=True, fastmath=False)
    def _settle(blocked, di, dj, step, into_free, into_blocked, ring, reach, width, sources,
                source_distances, distance):  # fmt: skip
        # One goal: bucket-queue Dijkstra over the implicit grid graph (links as made by
        # _links); ``distance`` is (ny * nx,), inf on entry, path lengths on return.
        ny, nx = blocked.shape
        count = ny * nx
        inverse = 1.0 / width
        flat_blocked = blocked.ravel()
        head = np.full(ring, -1, dtype=np.int32)
        after = np.empty(count, dtype=np.int32)  # doubly linked bucket lists
        before = np.empty(count, dtype=np.int32)
        slot = np.full(count, -1, dtype=np.int32)  # bucket of a queued node; -1, -2 settled
        first, queued = _enqueue(sources, source_distances, distance, inverse, head, before,
                                 after, slot)  # fmt: skip
        current = first
        while queued > 0:
            b = current % ring
            while head[b] >= 0:
                u = head[b]
                head[b] = after[u]
                if after[u] >= 0:
                    before[after[u]] = -1
                slot[u] = -2
                queued -= 1
                iu, ju = u // nx, u % nx
                from_blocked = flat_blocked[u]
                du = distance[u]
                inner = reach <= iu < ny - reach and reach <= ju < nx - reach
                for k in range(len(step)):
                    if not inner:
                        iv, jv = iu + di[k], ju + dj[k]
                        if iv < 0 or iv >= ny or jv < 0 or jv >= nx:
                            continue
                    v = u + step[k]
                    if flat_blocked[v]:
                        candidate = du + into_blocked[k]
                    elif from_blocked:
                        continue
                    else:
                        candidate = du + into_free[k]
                    if candidate < distance[v]:
                        state = slot[v]  # read only for the few links that shorten
                        if state == -2:  # a settled node keeps its final distance
                            continue
                        if state >= 0:  # unlink v from its bucket
                            if before[v] >= 0:
                                after[before[v]] = after[v]
                            else:
                                head[state] = after[v]
                            if after[v] >= 0:
                                before[after[v]] = before[v]
                        else:
                            queued += 1
                        distance[v] = candidate
                        # w >= width puts v in a later bucket; the max() guards rounding
                        nb = max(int(candidate * inverse), current + 1) % ring
                        before[v] = -1
                        after[v] = head[nb]
                        if head[nb] >= 0:
                            before[head[nb]] = v
                        head[nb] = v
                        slot[v] = nb
            current += 1

    @_numba.njit(cache=True, fastmath=False, parallel=True)
    def _fields(blocked, di, dj, weights, blocked_factor, width, sources, source_distances,
               source_starts, goals, xs, ys, far):  # fmt: skip
        # (n, ny, nx) residuals F - ||node - goal||, one _settle() per goal in parallel.
        ny, nx = blocked.shape
        n = len(goals)
        step, into_free, into_blocked, ring, reach = _links(di, dj, weights, blocked_factor,
                                                            width, nx)  # fmt: skip
        out = np.empty((n, ny, nx))
        for g in _numba.prange(n):
            distance = np.full(ny * nx, np.inf)
            lo, hi = source_starts[g], source_starts[g + 1]
            _settle(blocked, di, dj, step, into_free, into_blocked, ring, reach, width,
                    sources[lo:hi], source_distances[lo:hi], distance)  # fmt: skip
            for i in range(ny):
                for j in range(nx):
                    d = distance[i * nx + j]
                    if not d < np.inf:
                        d = far
                    dx, dy = xs[j] - goals[g, 0], ys[i] - goals[g, 1]
                    out[g, i, j] = d - np.sqrt(dx * dx + dy * dy)
        return out

    @_numba.njit(cache=True, fastmath=False)
    def _bilinear(flat, nx, scale, base_x, base_y, offset, top_x, top_y, dx, dy, out):
        # out[p, d] = the bilinear read of grid offset[d] at base + (dx, dy) * scale, in
        # grid units clipped to [0, top]: the numpy reader's operations, element by
        # element in the same order (no fast-math, so the same float64 results).
        rows, columns = dx.shape
        for p in range(rows):
            for d in range(columns):
                gx = min(max(dx[p, d] * scale + base_x[d], 0.0), top_x)
                gy = min(max(dy[p, d] * scale + base_y[d], 0.0), top_y)
                ix, iy = int(gx), int(gy)
                fx, fy = gx - ix, gy - iy
                index = iy * nx + ix + offset[d]
                r00, r10 = flat[index], flat[index + 1]
                r01, r11 = flat[index + nx], flat[index + nx + 1]
                r10 -= r00
                r11 -= r01
                r01 -= r00
                r11 -= r10
                out[p, d] = r00 + r10 * fx + (r01 + r11 * fx) * fy
        return out

    def _fields_one_goal_per_chunk(*args):
        # One goal per prange chunk (numba's default splits the goals in one block per
        # thread): a thread slowed by other load hands the rest to the other. Set from
        # Python, as numba cannot cache a kernel holding the chunk-size context manager.
        previous = _numba.set_parallel_chunksize(1)
        try:
            return _fields(*args)
        finally:
            _numba.set_parallel_chunksize(previous)

    compiled_fields = _fields_one_goal_per_chunk
    compiled_bilinear = _bilinear
