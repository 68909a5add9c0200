"""Localization by scan matching (the map -> odom estimate that AMCL gave the original): the
laser's beam ends are fitted to a likelihood field of the map's walls (robust least squares,
Cauchy loss, so tables, cones and objects that the map lacks count little), with a
weak prior at the odometry's prediction for directions the walls leave open (a corridor's
length). It tracks: the prediction must be within a few centimetres (scan to scan it is
millimetres); from far off it can settle in a local minimum (a wall's back face, a corridor's
staircase). A fit with too few beams near walls is reported as lost and not used."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from tiago_routine.models.occupancy_grid import OccupancyGrid
from tiago_routine.util.planar import scan_points

PRIOR_SIGMA = (0.2, 0.2, 0.1)  # m, m, rad: the prediction's weight in the fit
FIELD_STEP = 0.01  # m: the likelihood field's cell (the map is upsampled to about this)
DISTANCE_CAP = 0.5  # m: the field saturates here (far-off beams pull no harder)
LOSS_SCALE = 2.0  # residuals (in sigmas) beyond this count less and less (the Cauchy loss)
MAX_ITERATIONS = 30
STEP_TOLERANCE = 5e-4  # m or rad: a step this small ends the fit (the field's cells are 1 cm)
COST_TOLERANCE = 1e-4  # a step that lowers the cost by less than this fraction ends it too


@dataclass
class ScanMatcherSettings:
    beams: int = 120
    update_min_d: float = 0.0  # m of odometry between fits (amcl's name)
    update_min_a: float = 0.0  # rad of odometry between fits
    max_range: float = 8.0
    sigma: float = 0.05
    min_inlier_fraction: float = 0.35
    inlier_distance: float = 0.1

    @classmethod
    def from_config(cls, config: dict) -> ScanMatcherSettings:
        local = config["localization"]
        return cls(**{k: type(v)(local[k]) for k, v in vars(cls()).items() if k in local})


def moved_enough(
    since: tuple[float, float, float] | None,
    now: tuple[float, float, float],
    settings: ScanMatcherSettings,
) -> bool:
    """Whether odometry moved or turned enough between two poses (x, y, yaw) for a new fit
    (always without an earlier fit)."""
    if since is None:
        return True
    turned = abs(math.remainder(now[2] - since[2], math.tau))
    moved = math.hypot(now[0] - since[0], now[1] - since[1])
    return moved >= settings.update_min_d or turned >= settings.update_min_a


@dataclass
class Fit:
    pose: tuple[float, float, float]
    covariance: np.ndarray  # 3x3 over (x, y, yaw)
    inlier_fraction: float
    lost: bool


class ScanMatcher:
    def __init__(self, grid: OccupancyGrid, settings: ScanMatcherSettings | None = None) -> None:
        self.grid = grid
        self.settings = settings or ScanMatcherSettings()
        # Distance to the walls' surfaces from either side (a beam end inside a wall is as
        # wrong as one in front of it), on an upsampled grid so that it is measured to the
        # occupied cells' edges rather than their centres.
        upsample = max(1, round(grid.resolution / FIELD_STEP))
        fine = np.kron(grid.occupied, np.ones((upsample, upsample), bool))
        step = grid.resolution / upsample
        outside = ndimage.distance_transform_edt(~fine)
        inside = ndimage.distance_transform_edt(fine)
        distance = np.where(fine, inside, outside) * step - step / 2
        self.field = np.clip(distance, 0.0, DISTANCE_CAP)
        self._step = step
        # The field with its slopes (per m, along x then y) in one table, so one bilinear
        # look-up gives a beam's residual and its derivatives (the fit's analytic Jacobian).
        slope_y, slope_x = np.gradient(self.field, step)
        self._layers = np.stack([self.field, slope_x, slope_y], axis=-1).reshape(-1, 3)

    def distance(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Bilinear distance (m) from world points to the nearest wall surface, capped."""
        col = (xs - self.grid.origin[0]) / self._step - 0.5
        row = (ys - self.grid.origin[1]) / self._step - 0.5
        return ndimage.map_coordinates(self.field, [row, col], order=1, cval=DISTANCE_CAP)

    def field_and_slopes(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """(N, 3): the bilinear distance (as ``distance``) and its slopes along x and y at
        world points; beyond the field's edge the cap and no slope."""
        col = (xs - self.grid.origin[0]) / self._step - 0.5
        row = (ys - self.grid.origin[1]) / self._step - 0.5
        rows, cols = self.field.shape
        c0, r0 = np.floor(col).astype(int), np.floor(row).astype(int)
        inside = (r0 >= 0) & (c0 >= 0) & (r0 < rows - 1) & (c0 < cols - 1)
        index = np.where(inside, r0 * cols + c0, 0)
        fc, fr = (col - c0)[:, None], (row - r0)[:, None]
        layers = self._layers
        values = (layers[index] * (1 - fc) + layers[index + 1] * fc) * (1 - fr) + (
            layers[index + cols] * (1 - fc) + layers[index + cols + 1] * fc
        ) * fr
        values[~inside] = (DISTANCE_CAP, 0.0, 0.0)
        return values

    def beam_points(
        self, ranges: np.ndarray, angle_min: float, angle_increment: float
    ) -> np.ndarray:
        """(N, 2) beam ends in the laser frame, subsampled, valid ranges only."""
        ranges = np.asarray(ranges, float)
        step = max(1, len(ranges) // self.settings.beams)
        points = scan_points(ranges, angle_min, angle_increment)[::step]
        ranges = ranges[::step]
        valid = np.isfinite(ranges) & (ranges > 0.05) & (ranges < self.settings.max_range)
        return points[valid]

    def fit(
        self,
        points_in_base: np.ndarray,
        predicted: tuple[float, float, float],
    ) -> Fit:
        """The base pose in the map that best lays ``points_in_base`` (beam ends in the base
        frame) on the walls, starting from ``predicted``."""
        s = self.settings
        prior = np.asarray(predicted, float)
        prior_sigma = np.array(PRIOR_SIGMA)
        px, py = points_in_base[:, 0], points_in_base[:, 1]

        if len(points_in_base) < 10:
            return Fit(tuple(predicted), np.diag(prior_sigma**2), 0.0, True)

        def evaluate(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
            """Residuals, their Jacobian and the robust cost at pose ``p``."""
            c, sn = math.cos(p[2]), math.sin(p[2])
            rx, ry = c * px - sn * py, sn * px + c * py  # the beams turned, before the shift
            field, slope_x, slope_y = self.field_and_slopes(p[0] + rx, p[1] + ry).T
            residuals = np.concatenate([field / s.sigma, (p - prior) / prior_sigma])
            beams = np.column_stack([slope_x, slope_y, slope_y * rx - slope_x * ry])
            jacobian = np.vstack([beams / s.sigma, np.diag(1.0 / prior_sigma)])
            cost = LOSS_SCALE**2 * np.log1p((residuals / LOSS_SCALE) ** 2).sum()
            return residuals, jacobian, cost

        # Levenberg-Marquardt on iteratively reweighted normal equations (the Cauchy loss's
        # weights): three unknowns, so a 3x3 solve an iteration (scipy's least_squares took
        # about twice as long: its general trust region machinery, a numeric Jacobian).
        pose = prior.copy()
        residuals, jacobian, cost = evaluate(pose)
        damping = 1e-3
        for _ in range(MAX_ITERATIONS):
            weights = 1.0 / (1.0 + (residuals / LOSS_SCALE) ** 2)
            normal = jacobian.T @ (weights[:, None] * jacobian)
            gradient = jacobian.T @ (weights * residuals)
            step = np.linalg.solve(normal + damping * np.diag(np.diag(normal)), -gradient)
            trial = evaluate(pose + step)
            gain = cost - trial[2]
            if gain > 0:
                pose = pose + step
                residuals, jacobian, cost = trial
                damping = max(damping / 10, 1e-4)
            else:
                damping *= 10
            if np.abs(step).max() < STEP_TOLERANCE or 0 < gain < COST_TOLERANCE * cost:
                break
        weights = 1.0 / (1.0 + (residuals / LOSS_SCALE) ** 2)
        inliers = float(np.mean(residuals[:-3] * s.sigma < s.inlier_distance))
        try:
            covariance = np.linalg.inv(jacobian.T @ (weights[:, None] * jacobian))
        except np.linalg.LinAlgError:
            covariance = np.diag(prior_sigma**2)
        pose = (float(pose[0]), float(pose[1]), float(math.remainder(pose[2], math.tau)))
        return Fit(pose, covariance, inliers, inliers < s.min_inlier_fraction)
