"""The physics loop's pacing: sim time kept at a real-time factor of wall time, and the factor
measured, over one-second windows. Pure: it takes the clocks' readings and returns seconds."""

from __future__ import annotations

BEHIND_S = 0.5  # wall s behind the target: a slow machine; the pace restarts from here
WINDOW_S = 1.0  # wall s a measured real-time factor averages over


class Pacer:
    """``target`` sim s per wall s (0: as fast as possible)."""

    def __init__(self, target: float, sim: float, wall: float) -> None:
        self.target = target
        self.measured = 0.0
        self.restart(sim, wall)
        self._window = (wall, sim)

    def restart(self, sim: float, wall: float) -> None:
        """Pace from this instant on (after a pause: the paused wall time is not caught up)."""
        self._origin = (wall, sim)

    def delay(self, sim: float, wall: float) -> float:
        """Wall s to sleep so that sim time does not run ahead of the target. Fallen behind by
        more than BEHIND_S, the pace restarts rather than run in bursts to catch up."""
        if self.target <= 0:
            return 0.0
        ahead = (sim - self._origin[1]) / self.target - (wall - self._origin[0])
        if ahead < -BEHIND_S:
            self.restart(sim, wall)
        return max(0.0, ahead)

    def measure(self, sim: float, wall: float) -> bool:
        """True when a window ended: ``measured`` is then its real-time factor."""
        began_wall, began_sim = self._window
        if wall - began_wall < WINDOW_S:
            return False
        self.measured = (sim - began_sim) / (wall - began_wall)
        self._window = (wall, sim)
        return True
