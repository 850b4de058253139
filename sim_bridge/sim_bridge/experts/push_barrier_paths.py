"""Free-space paths for the PushBarrier pusher: shortest paths round convex obstacles, and
target sequences along them at a bounded speed (so demonstrations never teleport)."""

import heapq

import numpy as np
import shapely

TOUCH_TOLERANCE = 0.5  # px: paths may run along an obstacle's boundary, not into it


def exit_distance(
    polygon: shapely.Polygon, origin: np.ndarray, direction: np.ndarray, reach: float = 1024.0
) -> float:
    """How far a ray from `origin` along unit `direction` runs inside `polygon` (0 if outside)."""
    if not polygon.contains(shapely.Point(origin)):
        return 0.0
    ray = shapely.LineString([origin, origin + direction * reach])
    hits = shapely.get_coordinates(ray.intersection(polygon.exterior))
    if len(hits) == 0:
        return 0.0
    return float(np.linalg.norm(hits - origin, axis=1).max())


def shortest_path(
    start, goal, obstacles: list[shapely.Polygon], low: float, high: float
) -> list[np.ndarray]:
    """Shortest polyline from start to goal round the obstacles (a visibility graph), inside the
    square [low, high]^2. Obstacles that contain start or goal are ignored: the caller first
    leaves the obstacle it is in. Falls back to the straight line when no path exists."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    ends = [shapely.Point(start), shapely.Point(goal)]
    kept = [o for o in obstacles if not any(o.contains(e) for e in ends)]
    solid = [o.buffer(-TOUCH_TOLERANCE, join_style="mitre") for o in kept]
    direct = shapely.LineString([start, goal])
    if not any(direct.intersects(s) for s in solid):
        return [start, goal]
    corners = [shapely.get_coordinates(o.exterior)[:-1] for o in kept]
    nodes = np.concatenate([start[None], goal[None], *corners])
    inside = np.all((nodes >= low) & (nodes <= high), axis=1)
    inside[:2] = True
    for s in solid:
        inside &= ~shapely.contains_xy(s, nodes[:, 0], nodes[:, 1])
    inside[:2] = True
    nodes = nodes[inside]
    i, j = np.triu_indices(len(nodes), k=1)
    segments = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    blocked = np.zeros(len(segments), dtype=bool)
    for s in solid:
        blocked |= shapely.intersects(segments, s)
    i, j = i[~blocked], j[~blocked]
    lengths = np.linalg.norm(nodes[i] - nodes[j], axis=1)
    neighbours: list[list[tuple[float, int]]] = [[] for _ in nodes]
    for a, b, w in zip(i, j, lengths, strict=True):
        neighbours[a].append((w, b))
        neighbours[b].append((w, a))
    route = _dijkstra(neighbours, source=0, target=1)
    if route is None:
        return [start, goal]
    return [nodes[k] for k in route]


def _dijkstra(
    neighbours: list[list[tuple[float, int]]], source: int, target: int
) -> list[int] | None:
    best = {source: 0.0}
    parent = {source: -1}
    queue = [(0.0, source)]
    while queue:
        dist, node = heapq.heappop(queue)
        if node == target:
            route = [node]
            while parent[route[-1]] >= 0:
                route.append(parent[route[-1]])
            return route[::-1]
        if dist > best[node]:
            continue
        for w, nxt in neighbours[node]:
            if dist + w < best.get(nxt, np.inf):
                best[nxt] = dist + w
                parent[nxt] = node
                heapq.heappush(queue, (dist + w, nxt))
    return None


def targets_along(points: list[np.ndarray], speed: float) -> list[np.ndarray]:
    """Evenly spaced targets, at most `speed` px apart, from just after points[0] to points[-1]."""
    if speed <= 0:
        raise ValueError(f"speed must be positive, got {speed}")
    pts = np.asarray(points, dtype=float)
    if len(pts) == 2:  # a straight stretch, the common case
        total = float(np.hypot(*(pts[1] - pts[0])))
        if total < 1e-9:
            return []
        count = int(np.ceil(total / speed))
        return list(pts[0] + (pts[1] - pts[0]) * (np.arange(1, count + 1) / count)[:, None])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])  # np.interp needs strictly increasing arc length
    pts, seg = pts[keep], seg[seg > 1e-9]
    total = float(seg.sum())
    if total < 1e-9:
        return []
    count = int(np.ceil(total / speed))
    along = np.concatenate([[0.0], np.cumsum(seg)])
    wanted = total * np.arange(1, count + 1) / count
    xs = np.interp(wanted, along, pts[:, 0])
    ys = np.interp(wanted, along, pts[:, 1])
    return list(np.stack([xs, ys], axis=1))


def ramped_targets_along(
    points: list[np.ndarray],
    speeds: float | list[float],
    accel: float,
    start_speed: float,
    end_speed: float,
    turn_accel: float | None = None,
) -> list[np.ndarray]:
    """Targets along the polyline with a bounded change of commanded velocity.

    The spacing of the targets (the commanded speed, px per step) starts at `start_speed`,
    stays within the segment's entry of `speeds` (one per segment, or one for all), changes
    by at most `accel` per step, and brakes in time for `end_speed` at the end and, with
    `turn_accel`, for each corner: a turn by angle a is taken at most at turn_accel /
    (2 sin(a / 2)), so that the velocity vector jumps by at most turn_accel there."""
    pts = np.asarray(points, dtype=float)
    count = len(pts) - 1
    limits = np.broadcast_to(np.asarray(speeds, dtype=float), (max(count, 0),))
    if accel <= 0 or np.any(limits <= 0) or (turn_accel is not None and turn_accel <= 0):
        raise ValueError(
            f"speeds, accel and turn_accel must be positive: {speeds}, {accel}, {turn_accel}"
        )
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    keep = seg > 1e-9
    pts = np.concatenate([pts[:1], pts[1:][keep]])
    seg, limits = seg[keep], limits[keep]
    total = float(seg.sum())
    if total < 1e-9:
        return []
    along = np.concatenate([[0.0], np.cumsum(seg)])
    # Speed caps ahead: every corner (the slower of the turn limit and the next segment's
    # limit), and the end.
    caps = []
    heading = np.diff(pts, axis=0) / seg[:, None]
    for k in range(1, len(seg)):
        cap = limits[k]
        if turn_accel is not None:
            half_turn = np.sqrt(max(0.0, (1.0 - float(heading[k - 1] @ heading[k])) / 2.0))
            if half_turn > 1e-9:
                cap = min(cap, turn_accel / (2.0 * half_turn))
        caps.append((along[k], cap))
    caps.append((total, end_speed))
    wanted, s, v = [], 0.0, start_speed
    slowest = min(accel, float(limits.min()))  # never stall short of the end
    while total - s > 1e-9:
        here = int(np.searchsorted(along, s, side="right")) - 1
        # Either the step stays within cap c when it reaches the cap's point, or it ends short
        # of it slow enough to brake there in whole steps: v^2 + 2 a v <= c^2 + 2 a (at - s).
        brake = min(
            max(c, np.sqrt(accel * accel + c * c + 2.0 * accel * (at - s)) - accel)
            for at, c in caps
            if at > s + 1e-9
        )
        v = max(min(limits[min(here, len(limits) - 1)], v + accel, brake), slowest)
        s = min(total, s + v)
        wanted.append(s)
    xs = np.interp(wanted, along, pts[:, 0])
    ys = np.interp(wanted, along, pts[:, 1])
    return list(np.stack([xs, ys], axis=1))
