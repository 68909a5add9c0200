"""The package's exceptions: one base class, so callers can catch everything the routine raises.

Each error carries a human-readable reason that names the bad value and, where it helps, the
valid ones; nodes put that reason into logs and action results.
"""


class TiagoRoutineError(Exception):
    """Base class of every error raised by tiago_routine."""


class ConfigError(TiagoRoutineError):
    """A configuration file, parameter or scenario is malformed."""


class InvalidOrderError(ConfigError):
    """An order of object ids is not a permutation of the known ids."""


class Preempted(TiagoRoutineError):  # noqa: N818 - actionlib's word for the state
    """The client of an action asked it to stop."""


class SimRestartedError(TiagoRoutineError):
    """Sim time moved back: the simulator restarted, and a goal in flight means nothing now."""
