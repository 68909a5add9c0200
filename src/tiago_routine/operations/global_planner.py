"""The global planner: the cheapest 8-connected path on the costmap (Dijkstra from
scipy.sparse.csgraph), then shortened by line-of-sight over cells of no higher cost.
Raises PlanningError with the reason for a goal outside the map, in collision, or unreachable."""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from tiago_routine.errors import TiagoRoutineError
from tiago_routine.operations.costmap import Costmap

NEIGHBOURS = ((0, 1), (1, 0), (1, 1), (1, -1))  # each undirected edge once
ESCAPE_RADIUS = 0.3  # m around the start where only the escape margin must be kept
ESCAPE_MARGIN = 0.05  # m beyond the footprint: what sticks out above it, and a cell's rounding


GOAL_APPROACH_RADIUS = 0.4  # m around the goal where the goal margin replaces the lethal one


class PlanningError(TiagoRoutineError):
    """No path: the reason is the message. ``static`` is true when the map alone forbids the
    goal (outside it, inside a wall): clearing the obstacle layers cannot help."""

    def __init__(self, message: str, static: bool = False) -> None:
        super().__init__(message)
        self.static = static


class GoalInCollisionError(PlanningError):
    """The goal is nearer an obstacle than the robot needs."""


def goal_collision(costmap: Costmap, goal: tuple[float, float]) -> str | None:
    """Why a goal (inside the map) is in collision on the costmap as last updated: an obstacle
    nearer than the robot's radius plus the goal margin; None when it is not."""
    settings = costmap.settings
    row, col = (int(v) for v in costmap.grid.to_cell(*goal))
    needed = settings.robot_radius + settings.goal_margin
    clearance = float(costmap.distance[row, col])
    if clearance >= needed:
        return None
    return (
        f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is in collision: an obstacle is "
        f"{clearance:.2f} m away, the robot needs {needed:.3f} m"
    )


def plan(
    costmap: Costmap,
    start: tuple[float, float],
    goal: tuple[float, float],
    cost_scale: float = 4.0,
) -> np.ndarray:
    """World (N, 2) waypoints from start to goal (both included)."""
    grid = costmap.grid
    (start_row, start_col), (goal_row, goal_col) = (
        tuple(int(v) for v in grid.to_cell(*start)),
        tuple(int(v) for v in grid.to_cell(*goal)),
    )
    if not grid.inside(goal_row, goal_col):
        raise PlanningError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is outside the map", static=True)
    if not grid.inside(start_row, start_col):
        raise PlanningError(
            f"start ({start[0]:.2f}, {start[1]:.2f}) is outside the map", static=True
        )
    lethal = costmap.lethal
    settings = costmap.settings
    if costmap.static[goal_row, goal_col]:
        raise PlanningError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) is inside a wall", static=True)
    collision = goal_collision(costmap, goal)
    if collision:
        raise GoalInCollisionError(collision)
    goal_clearance = settings.robot_radius + settings.goal_margin
    passable = ~lethal
    rows, cols = np.ogrid[0 : grid.height, 0 : grid.width]
    # A goal may stand nearer than the lethal margin (at a table, between a table and a wall):
    # its last stretch only keeps the goal margin (the controller's stop margin).
    near_goal = (rows - goal_row) ** 2 + (cols - goal_col) ** 2 <= (
        GOAL_APPROACH_RADIUS / grid.resolution
    ) ** 2
    passable |= near_goal & (costmap.distance >= goal_clearance)
    _let_out(costmap, passable, start_row, start_col)
    weight = 1.0 + cost_scale * costmap.cost()
    graph, index = _graph(grid.resolution, passable, weight)
    width = passable.shape[1]
    goal_index, start_index = index[goal_row, goal_col], index[start_row, start_col]
    distances, predecessors = dijkstra(
        graph, directed=False, indices=goal_index, return_predecessors=True
    )
    if not np.isfinite(distances[start_index]):
        # The goal's component (what Dijkstra reached) tells which end is boxed in.
        reached = np.count_nonzero(np.isfinite(distances)) * grid.resolution**2
        enclosed = "the goal" if reached < passable.sum() * grid.resolution**2 / 2 else "the start"
        raise PlanningError(
            f"no path from ({start[0]:.2f}, {start[1]:.2f}) to ({goal[0]:.2f}, {goal[1]:.2f}): "
            f"{enclosed} is enclosed by obstacles (the goal's free region is {reached:.1f} m2)"
        )
    cells = [start_index]
    while cells[-1] != goal_index:
        cells.append(predecessors[cells[-1]])
    rows, cols = np.divmod(np.array(cells), width)
    xs, ys = grid.to_world(rows, cols)
    path = np.column_stack([xs, ys])
    path[0], path[-1] = start, goal
    return shortcut(costmap, path, weight)


def _let_out(costmap: Costmap, passable: np.ndarray, row: int, col: int) -> None:
    """Make a start inside the lethal margin able to leave: near it, cells with the escape
    margin are passable (the tucked arm and the torso reach 0.28 m at the table's height: the
    bare footprint would let them brush a table top)."""
    grid, settings = costmap.grid, costmap.settings
    rows, cols = np.ogrid[0 : grid.height, 0 : grid.width]
    near = (rows - row) ** 2 + (cols - col) ** 2 <= (ESCAPE_RADIUS / grid.resolution) ** 2
    passable |= near & (costmap.distance >= settings.robot_radius + ESCAPE_MARGIN)
    passable[row, col] = True


def _graph(resolution: float, passable: np.ndarray, weight: np.ndarray):
    """The 8-connected graph of the passable cells (edges cost length times the mean weight of
    their ends) and the cells' node indices."""
    height, width = passable.shape
    index = np.arange(height * width).reshape(height, width)
    sources, targets, costs = [], [], []
    for d_row, d_col in NEIGHBOURS:
        rows = slice(0, height - d_row)
        cols = slice(max(0, -d_col), width - max(0, d_col))
        rows_to = slice(d_row, height)
        cols_to = slice(max(0, d_col), width - max(0, -d_col))
        both = passable[rows, cols] & passable[rows_to, cols_to]
        length = math.hypot(d_row, d_col) * resolution
        edge_cost = length * 0.5 * (weight[rows, cols] + weight[rows_to, cols_to])
        sources.append(index[rows, cols][both])
        targets.append(index[rows_to, cols_to][both])
        costs.append(edge_cost[both])
    sources, targets, costs = (np.concatenate(v) for v in (sources, targets, costs))
    return csr_matrix((costs, (sources, targets)), shape=(height * width,) * 2), index


def route_costs(
    costmap: Costmap,
    origin: tuple[float, float],
    points: list[tuple[float, float]],
    cost_scale: float = 4.0,
) -> list[float]:
    """The cost ``plan`` would minimize from ``origin`` to each of ``points`` (one Dijkstra
    for all; inf for a point outside the map, in the lethal margin, or unreachable). The
    origin may stand inside the lethal margin (a robot at a table), as ``plan``'s start."""
    grid = costmap.grid
    row, col = (int(v) for v in grid.to_cell(*origin))
    if not grid.inside(row, col):
        return [math.inf] * len(points)
    passable = ~costmap.lethal
    _let_out(costmap, passable, row, col)
    graph, index = _graph(grid.resolution, passable, 1.0 + cost_scale * costmap.cost())
    distances = dijkstra(graph, directed=False, indices=index[row, col])
    costs = []
    for x, y in points:
        r, c = (int(v) for v in grid.to_cell(x, y))
        costs.append(float(distances[index[r, c]]) if grid.inside(r, c) else math.inf)
    return costs


def shortcut(costmap: Costmap, path: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Drop waypoints while the straight segment between the kept ones crosses no cell
    costlier than the worst cell of the part it replaces, and no lethal cell (greedy,
    deterministic)."""
    if len(path) <= 2:
        return path
    grid = costmap.grid
    weight = np.where(costmap.lethal, np.inf, weight)  # a shortcut never crosses lethal cells
    rows, cols = grid.to_cell(path[:, 0], path[:, 1])
    rows, cols = np.clip(rows, 0, grid.height - 1), np.clip(cols, 0, grid.width - 1)
    along = np.where(np.isfinite(weight[rows, cols]), weight[rows, cols], 0.0)
    kept, i = [0], 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1:
            limit = along[i : j + 1].max() + 1e-9
            if _segment_max(grid, weight, path[i], path[j]) <= limit:
                break
            j -= 1
        kept.append(j)
        i = j
    return path[kept]


def _segment_max(grid, weight: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    count = max(2, int(np.linalg.norm(b - a) / (grid.resolution / 2)) + 1)
    t = np.linspace(0.0, 1.0, count)
    xs, ys = a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t
    rows, cols = grid.to_cell(xs, ys)
    if not grid.inside(rows, cols).all():
        return math.inf
    return float(weight[rows, cols].max())


def path_cost(costmap: Costmap, path: np.ndarray, cost_scale: float = 4.0) -> float:
    """The cost ``plan`` minimizes (length times 1 + cost_scale * cost) along ``path`` on the
    costmap as it is now; inf if it passes within the footprint (+ the escape margin) of an
    obstacle away from its ends (where ``plan`` allows that too) or leaves the map."""
    grid, settings = costmap.grid, costmap.settings
    points = densify(np.asarray(path, float), grid.resolution / 2)
    rows, cols = grid.to_cell(points[:, 0], points[:, 1])
    if not grid.inside(rows, cols).all():
        return math.inf
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    inner = (along > ESCAPE_RADIUS) & (along < along[-1] - GOAL_APPROACH_RADIUS)
    distance = costmap.distance[rows, cols]
    if np.any(inner & (distance < settings.robot_radius + ESCAPE_MARGIN)):
        return math.inf
    weight = 1.0 + cost_scale * costmap.cost(distance)  # the path's cells only
    return float(np.sum(steps * 0.5 * (weight[:-1] + weight[1:])))


def worth_switching(
    costmap: Costmap,
    current: np.ndarray,
    candidate: np.ndarray,
    cost_scale: float,
    hysteresis: float,
) -> bool:
    """Whether a replanned ``candidate`` should replace the rest of the ``current`` plan: the
    current one is blocked, or the candidate is cheaper by more than the ``hysteresis``
    fraction. Without it two near-equal ways round an obstacle (the divider) swap at every
    replan as the sensors' marks change, and the robot turns back and forth."""
    now = path_cost(costmap, current, cost_scale)
    return (
        not math.isfinite(now)
        or path_cost(costmap, candidate, cost_scale) < (1.0 - hysteresis) * now
    )


def densify(path: np.ndarray, spacing: float) -> np.ndarray:
    """Waypoints at most ``spacing`` apart along the same polyline."""
    points = [path[0]]
    for a, b in itertools.pairwise(path):
        count = max(1, math.ceil(np.linalg.norm(b - a) / spacing))
        for t in np.linspace(0, 1, count + 1)[1:]:
            points.append(a + (b - a) * t)
    return np.array(points)
