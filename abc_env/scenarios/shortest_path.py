"""Exact shortest paths of a disc robot among polygonal obstacles.

A disc of radius ``a`` avoids a polygon exactly when its centre stays out of the polygon
grown by ``a`` (the Minkowski sum with the disc): straight edges pushed out by ``a`` joined
by circular arcs of radius ``a`` around the convex vertices. A shortest path of the
centre is then a chain of straight segments tangent to those corner circles and arcs
along them (the grown edges are the outer tangents of consecutive corner circles). We
build that tangent visibility graph exactly:

* nodes: the start and goal points, and every tangent point on a corner circle;
* segment edges: the collision-free common tangents of every pair of corner circles and
  of every point with every circle (plus point-to-point segments), each of length its
  Euclidean length;
* arc edges: consecutive tangent points along the exterior arc of each corner circle,
  each of length ``a * angle``;

and run Dijkstra on it. Lengths are exact up to floating point. The world's walls shrink
the free box to ``[a, W - a] x [a, H - a]``: being convex they never bend a shortest path,
they only rule out segments and arcs that leave the box (checked exactly). Segment
collision tests are exact; an arc is also checked against *other* grown obstacles, which
matters only when grown obstacles overlap, by sampling it every degree (an overlap
thinner than that chord, at most ``a * (1 - cos 0.5°) ≈ 4e-5 a`` deep, could be missed).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import networkx as nx
import numpy as np

from abc_env.world import geometry

__all__ = ["ShortestPaths"]

_TAU = 2.0 * np.pi

_CircleNode = tuple[str, int, int]
"""A tangent point's graph node: ``("c", circle index, its index among the circle's)``."""
_PointNode = tuple[str, int]
"""A query point's graph node: ``("p", point index)``."""
_CircleEntries = list[list[tuple[float, _CircleNode]]]
"""Per corner circle, (angle from the arc's start in radians, node) of its tangent points."""


def _ccw(polygon: np.ndarray) -> np.ndarray:
    """Return ``polygon`` ((k, 2)) with counter-clockwise vertex order."""
    x, y = polygon[:, 0], polygon[:, 1]
    area2 = np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)
    return polygon if area2 > 0 else polygon[::-1]


def _segment_segment_distance(
    p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray
) -> np.ndarray:
    """Distance between segments pq and ab, broadcasting over leading axes.

    Args:
        p: (..., 2) first segments' starts.
        q: (..., 2) first segments' ends.
        a: (..., 2) second segments' starts.
        b: (..., 2) second segments' ends.

    Returns:
        (...,) float64 distances, 0 where the segments cross or touch.
    """

    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d1 = cross(q - p, a - p)
    d2 = cross(q - p, b - p)
    d3 = cross(b - a, p - a)
    d4 = cross(b - a, q - a)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    distance = np.minimum(
        np.minimum(
            geometry.point_segment_distance(p, a, b), geometry.point_segment_distance(q, a, b)
        ),
        np.minimum(
            geometry.point_segment_distance(a, p, q), geometry.point_segment_distance(b, p, q)
        ),
    )
    return np.where(crossing, 0.0, distance)


class ShortestPaths:
    """Shortest collision-free paths for a disc among polygons, on the exact tangent graph.

    Build once per map, then ask for lengths or paths between any free points.

    Args:
        obstacles: polygons, each (k, 2) float64 vertices (either orientation, concave
            allowed), world units.
        radius: the robot radius ``a``, world units; obstacles are grown by it.
        bounds: (xmin, ymin, xmax, ymax) of the world, world units, or None for an
            unbounded plane.
        tolerance: slack, world units, when testing whether a segment keeps ``radius``
            from an obstacle; tangent segments touch the grown boundary exactly, so some
            slack is needed against rounding.
    """

    def __init__(
        self,
        obstacles: Sequence[np.ndarray],
        radius: float,
        bounds: tuple[float, float, float, float] | None = None,
        *,
        tolerance: float = 1e-7,
    ) -> None:
        self.radius = float(radius)
        self.tolerance = float(tolerance)
        self.bounds = bounds
        self.obstacles = tuple(_ccw(np.asarray(p, dtype=np.float64)) for p in obstacles)
        self._edges = geometry.polygon_edges(self.obstacles)
        centers, starts, spans = [], [], []
        for polygon in self.obstacles:
            previous = np.roll(polygon, 1, axis=0)
            following = np.roll(polygon, -1, axis=0)
            incoming = polygon - previous
            outgoing = following - polygon
            turn = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
            # Outward normals of a counter-clockwise polygon point to the right of an edge.
            angle_in = np.arctan2(-incoming[:, 0], incoming[:, 1])
            angle_out = np.arctan2(-outgoing[:, 0], outgoing[:, 1])
            convex = turn > 0
            centers.append(polygon[convex])
            starts.append(angle_in[convex])
            spans.append(np.mod(angle_out - angle_in, _TAU)[convex])
        self._centers = np.concatenate(centers) if centers else np.zeros((0, 2))
        self._arc_start = np.concatenate(starts) if starts else np.zeros(0)
        self._arc_span = np.concatenate(spans) if spans else np.zeros(0)
        self._circle_graph, self._circle_nodes = self._build_circle_graph()

    # ------------------------------------------------------------------ geometry tests
    def _segments_free(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        """(S,) bool: whether each segment p->q ((S, 2) each) keeps the disc clear."""
        ok = np.ones(len(p), dtype=bool)
        if self.bounds is not None:
            ok &= self._points_in_box(p, self.bounds) & self._points_in_box(q, self.bounds)
        if len(self._edges) and len(p):
            a, b = self._edges[:, 0], self._edges[:, 1]
            for chunk in np.array_split(np.arange(len(p)), max(1, len(p) // 2000)):
                distance = _segment_segment_distance(
                    p[chunk, None], q[chunk, None], a[None], b[None]
                ).min(axis=1)
                ok[chunk] &= distance >= self.radius - self.tolerance
        return ok

    def _points_in_box(
        self, points: np.ndarray, bounds: tuple[float, float, float, float]
    ) -> np.ndarray:
        """(...,) bool: whether each point ((..., 2)) keeps the disc inside ``bounds``."""
        xmin, ymin, xmax, ymax = bounds
        lo = np.array([xmin, ymin]) + self.radius - self.tolerance
        hi = np.array([xmax, ymax]) - self.radius + self.tolerance
        return np.all((points >= lo) & (points <= hi), axis=-1)

    def _arc_free(self, circle: int, rel_from: float, rel_to: float) -> bool:
        """Whether the exterior arc of ``circle`` between two relative angles is free."""
        start = self._arc_start[circle]
        angles = start + np.linspace(
            rel_from, rel_to, max(2, int(np.degrees(rel_to - rel_from)) + 2)
        )
        if self.bounds is not None:
            # The box test is exact if the arc's axis-extreme angles are tested too.
            quarter = np.arange(4) * (np.pi / 2)
            rel = np.mod(quarter - start, _TAU)
            angles = np.concatenate([angles, start + rel[(rel >= rel_from) & (rel <= rel_to)]])
        points = self._centers[circle] + self.radius * np.stack(
            [np.cos(angles), np.sin(angles)], axis=1
        )
        if self.bounds is not None and not self._points_in_box(points, self.bounds).all():
            return False
        for polygon in self.obstacles:
            clearance = geometry.point_polygon_distance(points, polygon)
            if (clearance < self.radius - self.tolerance).any():
                return False
        return True

    # ------------------------------------------------------------------ tangents
    def _tangents(
        self, ci: np.ndarray, ri: np.ndarray, cj: np.ndarray, rj: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Common tangents of circle pairs with signed radii.

        Args:
            ci: (m, 2) first centres.
            ri: (m,) first signed radii (0 for a point).
            cj: (m, 2) second centres.
            rj: (m,) second signed radii.

        Returns:
            ``(ti, tj, pair)``: (t, 2) tangent points on the first and second circles
            and (t,) the index of the pair each tangent belongs to; two tangents per
            pair with a solution (one for two points).
        """
        delta = cj - ci
        distance = np.linalg.norm(delta, axis=1)
        safe = np.where(distance > 0, distance, 1.0)
        k = (rj - ri) / safe
        has = (distance > 1e-12) & (np.abs(k) <= 1.0)
        unit = delta / safe[:, None]
        perp = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
        h = np.sqrt(np.clip(1.0 - k**2, 0.0, None))
        ti_parts, tj_parts, pair_parts = [], [], []
        for sign in (1.0, -1.0):
            normal = k[:, None] * unit + sign * h[:, None] * perp
            ti_parts.append(ci - ri[:, None] * normal)
            tj_parts.append(cj - rj[:, None] * normal)
            keep = has if sign > 0 else has & ~((ri == 0) & (rj == 0))
            pair_parts.append(np.where(keep, np.arange(len(ci)), -1))
        ti, tj = np.concatenate(ti_parts), np.concatenate(tj_parts)
        pair = np.concatenate(pair_parts)
        keep = pair >= 0
        return ti[keep], tj[keep], pair[keep]

    def _relative_angle(self, circle: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(t,) angle of ``points`` on their circles measured from the arc's start, radians."""
        vector = points - self._centers[circle]
        angle = np.arctan2(vector[:, 1], vector[:, 0]) - self._arc_start[circle]
        return np.mod(angle + 1e-9, _TAU) - 1e-9

    def _build_circle_graph(self) -> tuple[nx.Graph, _CircleEntries]:
        graph = nx.Graph()
        m = len(self._centers)
        nodes: _CircleEntries = [[] for _ in range(m)]
        if m == 0:
            return graph, nodes
        i, j = np.triu_indices(m, k=1)
        a = self.radius
        ci, cj = self._centers[i], self._centers[j]
        pieces = []
        for rj_sign in (1.0, -1.0):  # outer, then inner tangents
            ti, tj, pair = self._tangents(ci, np.full(len(i), a), cj, np.full(len(i), rj_sign * a))
            pieces.append((ti, tj, i[pair], j[pair]))
        ti = np.concatenate([p[0] for p in pieces])
        tj = np.concatenate([p[1] for p in pieces])
        owner_i = np.concatenate([p[2] for p in pieces])
        owner_j = np.concatenate([p[3] for p in pieces])
        self._add_segments(graph, nodes, ti, tj, owner_i, owner_j)
        return graph, nodes

    def _add_segments(
        self,
        graph: nx.Graph,
        nodes: _CircleEntries,
        ti: np.ndarray,
        tj: np.ndarray,
        owner_i: np.ndarray,
        owner_j: np.ndarray,
        point_ids: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Add the free segments ti->tj ((S, 2) each) to ``graph``.

        Owners are the circle index of each end, or -1 for an end that is one of the
        query points, whose node index ``point_ids`` then gives.
        """
        free = self._segments_free(ti, tj)
        length = np.linalg.norm(tj - ti, axis=1)
        rel = []
        for owner, t in ((owner_i, ti), (owner_j, tj)):
            values = np.full(len(t), np.nan)
            on = owner >= 0
            if on.any():
                values[on] = self._relative_angle(owner[on], t[on])
            rel.append(values)
        for index in np.flatnonzero(free):
            ends: list[_CircleNode | _PointNode] = []
            for side, (owner, t) in enumerate(((owner_i, ti), (owner_j, tj))):
                circle = int(owner[index])
                if circle >= 0:
                    node = ("c", circle, len(nodes[circle]))
                    angle = float(rel[side][index])
                    nodes[circle].append((angle, node))
                    graph.add_node(node, xy=t[index], circle=circle, rel=angle)
                    ends.append(node)
                elif point_ids is None:
                    raise ValueError("_add_segments: a query-point end (owner -1) needs point_ids")
                else:
                    ends.append(("p", int(point_ids[side][index])))
            graph.add_edge(ends[0], ends[1], weight=float(length[index]))

    def _add_arcs(self, graph: nx.Graph, nodes: _CircleEntries) -> None:
        for circle, entries in enumerate(nodes):
            entries = sorted(
                (rel, node)
                for rel, node in entries
                if -self.tolerance <= rel <= self._arc_span[circle] + 1e-9
            )
            for (rel0, node0), (rel1, node1) in itertools.pairwise(entries):
                if self._arc_free(circle, max(rel0, 0.0), min(rel1, self._arc_span[circle])):
                    graph.add_edge(node0, node1, weight=self.radius * max(rel1 - rel0, 0.0))

    def _graph_with_points(self, points: np.ndarray, pairs: np.ndarray) -> nx.Graph:
        """The tangent graph with ``points`` ((P, 2)) added as nodes ``("p", index)``.

        ``pairs`` ((Q, 2) int) are the point pairs joined by a direct segment where it is
        free (a shortest path bends only on the grown obstacles, so no other pair of
        query points is ever on one).
        """
        graph = self._circle_graph.copy()
        nodes = [list(entries) for entries in self._circle_nodes]
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        for index in range(len(points)):
            graph.add_node(("p", index), xy=points[index])
        m, count = len(self._centers), len(points)
        if m:
            p_index, c_index = np.divmod(np.arange(count * m), m)
            # A point has two tangents to a circle; radius +a finds both lines.
            ti, tj, pair = self._tangents(
                points[p_index],
                np.zeros(len(p_index)),
                self._centers[c_index],
                np.full(len(p_index), self.radius),
            )
            self._add_segments(
                graph,
                nodes,
                ti,
                tj,
                np.full(len(pair), -1),
                c_index[pair],
                point_ids=(p_index[pair], np.full(len(pair), -1)),
            )
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            self._add_segments(
                graph,
                nodes,
                points[i],
                points[j],
                np.full(len(i), -1),
                np.full(len(i), -1),
                point_ids=(i, j),
            )
        self._add_arcs(graph, nodes)
        return graph

    # ------------------------------------------------------------------ queries
    def lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Shortest path length from each start to its goal.

        Args:
            starts: (n, 2) float64 start points, world units (free of the grown obstacles).
            goals: (n, 2) float64 goal points, world units.

        Returns:
            (n,) float64 lengths, world units; ``inf`` where a goal cannot be reached.
        """
        starts = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
        goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
        # A free straight segment is the shortest path: only the others need the graph.
        out = np.linalg.norm(goals - starts, axis=1)
        blocked = np.flatnonzero(~self._segments_free(starts, goals))
        n = len(blocked)
        if n == 0:
            return out
        points = np.concatenate([starts[blocked], goals[blocked]])
        graph = self._graph_with_points(points, np.stack([np.arange(n), n + np.arange(n)], 1))
        for index, robot in enumerate(blocked):
            try:
                out[robot] = nx.dijkstra_path_length(graph, ("p", index), ("p", n + index))
            except nx.NetworkXNoPath:
                out[robot] = np.inf
        return out

    def length(self, start: np.ndarray, goal: np.ndarray) -> float:
        """Shortest path length from ``start`` to ``goal`` ((2,) each), world units."""
        return float(self.lengths(np.asarray(start)[None], np.asarray(goal)[None])[0])

    def path(self, start: np.ndarray, goal: np.ndarray, arc_step: float = 0.1) -> np.ndarray:
        """The shortest path as a polyline, arcs sampled every ``arc_step`` radians.

        Args:
            start: (2,) start point, world units.
            goal: (2,) goal point, world units.
            arc_step: angular spacing of the points that draw each arc, radians.

        Returns:
            (m, 2) float64 points from ``start`` to ``goal``; empty (0, 2) if unreachable.
        """
        points = np.stack([np.asarray(start, float), np.asarray(goal, float)])
        graph = self._graph_with_points(points, np.array([[0, 1]]))
        try:
            route = nx.dijkstra_path(graph, ("p", 0), ("p", 1))
        except nx.NetworkXNoPath:
            return np.zeros((0, 2))
        out = [points[0]]
        for node0, node1 in itertools.pairwise(route):
            data0, data1 = graph.nodes[node0], graph.nodes[node1]
            circle = data0.get("circle")
            if circle is not None and circle == data1.get("circle"):
                rel0, rel1 = data0["rel"], data1["rel"]
                count = max(2, int(abs(rel1 - rel0) / arc_step) + 2)
                angles = self._arc_start[circle] + np.linspace(rel0, rel1, count)[1:]
                out.extend(
                    self._centers[circle]
                    + self.radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
                )
            else:
                out.append(data1["xy"])
        return np.array(out)
