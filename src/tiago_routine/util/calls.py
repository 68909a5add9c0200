"""Bounded calls: rospy's service calls have no time-out, and a server that accepts a request
and never answers would hang its caller for ever."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any


class CallTimeoutError(TimeoutError):
    """The call did not return within its time-out (it goes on in a daemon thread)."""


def call_with_timeout(function: Callable[..., Any], timeout: float, *args, **kwargs) -> Any:
    """``function(*args, **kwargs)`` if it returns (or raises) within ``timeout`` wall s."""
    outcome: dict[str, Any] = {}

    def target() -> None:
        try:
            outcome["value"] = function(*args, **kwargs)
        except BaseException as error:  # handed to the caller
            outcome["error"] = error

    worker = threading.Thread(target=target, daemon=True)
    worker.start()
    worker.join(timeout)
    if worker.is_alive():
        raise CallTimeoutError(f"no answer within {timeout:.1f} s")
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]
