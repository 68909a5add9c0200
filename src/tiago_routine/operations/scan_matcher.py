"""Localization by scan matching (the map -> odom estimate that AMCL gave the original): the
laser's beam ends are fitted to a likelihood field of the map's walls (scipy least squares
with a robust loss, so tables, cones and objects that the map lacks count little), with a
weak prior at the odometry's prediction for directions the walls leave open (a corridor's
length). It tracks: the prediction must be within a few centimetres (scan to scan it is
millimetres); from far off it can settle in a local minimum (a wall's back face, a corridor's
staircase). A fit with too few beams near walls is reported as lost and not used."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.optimize import least_squares

from tiago_routine.models.occupancy_grid import OccupancyGrid
from tiago_routine.util.planar import scan_points

PRIOR_SIGMA = (0.2, 0.2, 0.1)  # m, m, rad: the prediction's weight in the fit
FIELD_STEP = 0.01  # m: the likelihood field's cell (the map is upsampled to about this)
DISTANCE_CAP = 0.5  # m: the field saturates here (far-off beams pull no harder)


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

    def distance(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Bilinear distance (m) from world points to the nearest wall surface, capped."""
        col = (xs - self.grid.origin[0]) / self._step - 0.5
        row = (ys - self.grid.origin[1]) / self._step - 0.5
        return ndimage.map_coordinates(self.field, [row, col], order=1, cval=DISTANCE_CAP)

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

        def transformed(p):
            c, sn = math.cos(p[2]), math.sin(p[2])
            return p[0] + c * px - sn * py, p[1] + sn * px + c * py

        def residuals(p):
            xs, ys = transformed(p)
            return np.concatenate([self.distance(xs, ys) / s.sigma, (p - prior) / prior_sigma])

        if len(points_in_base) < 10:
            return Fit(tuple(predicted), np.diag(prior_sigma**2), 0.0, True)
        result = least_squares(
            residuals, prior, loss="cauchy", f_scale=2.0, diff_step=1e-3, max_nfev=60
        )
        xs, ys = transformed(result.x)
        inliers = float(np.mean(self.distance(xs, ys) < s.inlier_distance))
        jacobian = result.jac
        try:
            covariance = np.linalg.inv(jacobian.T @ jacobian) * 1.0
        except np.linalg.LinAlgError:
            covariance = np.diag(prior_sigma**2)
        pose = (
            float(result.x[0]),
            float(result.x[1]),
            float(math.remainder(result.x[2], math.tau)),
        )
        return Fit(pose, covariance, inliers, inliers < s.min_inlier_fraction)
