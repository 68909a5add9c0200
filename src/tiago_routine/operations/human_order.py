"""HumanOrder: the choices of the human node (the course's ``human_node``), without ROS.

The original human node answered ``all_objs: true`` with a random order of the three object
ids and ``all_objs: false`` with one random id. Here the randomness is seeded for reproducible
runs, and an order can be fixed outright (for tests and demonstrations).
"""

from __future__ import annotations

import random
import re
from collections.abc import Callable, Sequence

from tiago_routine.errors import InvalidOrderError, TiagoRoutineError
from tiago_routine.util.calls import call_with_timeout


def parse_order(value: object) -> tuple[int, ...] | None:
    """Read an order given as a list of ints or a string like ``"3,1,2"`` / ``"[3 1 2]"``.

    ``None`` or an empty string mean "no fixed order". Raises InvalidOrderError on anything
    that is not a list of integers.
    """
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    if isinstance(value, str):
        tokens: Sequence[object] = [t for t in re.split(r"[\s,\[\]()]+", value) if t]
    elif isinstance(value, Sequence):
        tokens = value
    else:
        raise InvalidOrderError(f"order must be a list of ids, got {value!r}")
    ids = []
    for token in tokens:
        if isinstance(token, int) and not isinstance(token, bool):
            ids.append(token)
        elif isinstance(token, str) and re.fullmatch(r"[+-]?\d+", token):
            ids.append(int(token))
        else:
            raise InvalidOrderError(f"order must be a list of integer ids, got {value!r}")
    return tuple(ids)


def order_problem(ids: Sequence[int], valid_ids: Sequence[int]) -> str:
    """Why ``ids`` is not an order of all of ``valid_ids`` (each once); "" when it is."""
    ids, valid = list(ids), sorted(valid_ids)
    if not ids:
        return "an empty order"
    unknown = sorted(set(ids) - set(valid))
    if unknown:
        return f"unknown ids {unknown} in {ids} (valid: {valid})"
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        return f"ids {repeated} more than once in {ids}"
    missing = sorted(set(valid) - set(ids))
    if missing:
        return f"ids {missing} missing from {ids}"
    return ""


def ask_valid_order(
    ask: Callable[[], Sequence[int]],
    valid_ids: Sequence[int],
    attempts: int,
    timeout: float,
    warn: Callable[[str], None] = lambda _: None,
) -> list[int]:
    """Ask (each call bounded by ``timeout`` s) until an order of all ``valid_ids`` comes, at
    most ``attempts`` times; InvalidOrderError names every bad answer. ``ask`` raises
    TiagoRoutineError when the service fails."""
    reasons = []
    for attempt in range(1, attempts + 1):
        try:
            ids = list(call_with_timeout(ask, timeout))
        except (TiagoRoutineError, TimeoutError) as error:
            reasons.append(f"ask {attempt}: {error}")
        else:
            problem = order_problem(ids, valid_ids)
            if not problem:
                return ids
            reasons.append(f"ask {attempt}: {problem}")
        warn(reasons[-1])
    raise InvalidOrderError("no valid order from the human node: " + "; ".join(reasons))


class HumanOrder:
    """Chooses the order in which the objects are fetched.

    Args:
        object_ids: the ids the human may choose from (the pickable objects, 1..3).
        seed: seed of the random choices; None draws a fresh one.
        fixed_order: if given, every full order is this permutation of ``object_ids`` and
            single choices walk through it cyclically.
    """

    def __init__(
        self,
        object_ids: Sequence[int],
        seed: int | None = None,
        fixed_order: Sequence[int] | None = None,
    ) -> None:
        if not object_ids:
            raise InvalidOrderError("the human node needs at least one object id to choose from")
        self._ids = tuple(int(i) for i in object_ids)
        self._rng = random.Random(seed)
        self._fixed = None if fixed_order is None else tuple(fixed_order)
        self._next_single = 0
        if self._fixed is not None and sorted(self._fixed) != sorted(self._ids):
            raise InvalidOrderError(
                f"fixed order {list(self._fixed)} is not a permutation of the object ids "
                f"{sorted(self._ids)}"
            )

    @property
    def object_ids(self) -> tuple[int, ...]:
        return self._ids

    def all_objects(self) -> list[int]:
        """The order of every object: the fixed one, or a random permutation."""
        if self._fixed is not None:
            return list(self._fixed)
        order = list(self._ids)
        self._rng.shuffle(order)
        return order

    def one_object(self) -> int:
        """A single id: the next of the fixed order, or a random one."""
        if self._fixed is not None:
            chosen = self._fixed[self._next_single % len(self._fixed)]
            self._next_single += 1
            return chosen
        return self._rng.choice(self._ids)
