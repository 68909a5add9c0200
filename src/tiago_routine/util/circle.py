"""Circle (the original's util Circle) and its least-squares fit to 2-D points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares  # at import: a node pays it at start, not at a fit


@dataclass(frozen=True)
class Circle:
    x: float
    y: float
    radius: float
    rms: float = 0.0  # of the fit's radial residuals


def fit_circle(points: np.ndarray) -> Circle:
    """Geometric least-squares circle (radial residuals), started from the algebraic (Kasa)
    fit. A laser sees only the near arc of a cylinder; the geometric fit does not shrink
    such arcs as the algebraic one does."""
    points = np.asarray(points, float)
    if len(points) < 3:
        raise ValueError(f"a circle needs at least 3 points, got {len(points)}")
    x, y = points[:, 0], points[:, 1]
    a = np.column_stack([x, y, np.ones_like(x)])
    (cx2, cy2, c), *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    cx, cy = cx2 / 2, cy2 / 2
    r0 = float(np.sqrt(max(c + cx**2 + cy**2, 1e-12)))

    def residuals(p):
        return np.hypot(x - p[0], y - p[1]) - p[2]

    def jacobian(p):  # analytic: finite differences cost 2.4 times the fit
        dx, dy = x - p[0], y - p[1]
        d = np.maximum(np.hypot(dx, dy), 1e-12)
        return np.column_stack([-dx / d, -dy / d, -np.ones_like(d)])

    fit = least_squares(residuals, [cx, cy, r0], jac=jacobian, method="lm")
    cx, cy, radius = fit.x
    return Circle(float(cx), float(cy), float(abs(radius)), float(np.sqrt(np.mean(fit.fun**2))))
