"""HumanNode: the ``/human_objects_srv`` service (``Objs``), standing in for the course's node.

Semantics as the original: ``all_objs: true`` → a random order of the object ids;
``all_objs: false`` → one random id; ``ready: false`` → an empty answer, then the node shuts
down. Parameters: ``~seed`` (int, reproducible orders), ``~order`` (a fixed order such as
``"3,1,2"``; anything that is not a permutation of the object ids stops the node at start).
The choice itself lives in :class:`tiago_routine.operations.human_order.HumanOrder`.
"""

from __future__ import annotations

import threading

import rospy

from tiago_routine.errors import InvalidOrderError, TiagoRoutineError
from tiago_routine.models.object_catalog import load_catalog
from tiago_routine.operations.human_order import HumanOrder, parse_order
from tiago_routine.srv import Objs, ObjsRequest, ObjsResponse

SERVICE_NAME = "/human_objects_srv"
# Wall-clock delay between answering ready=false and shutting down, so the reply is sent first.
SHUTDOWN_DELAY_S = 0.2


class HumanNode:
    """Wires a HumanOrder to the ``Objs`` service."""

    def __init__(self, chooser: HumanOrder) -> None:
        self._chooser = chooser
        self._service = rospy.Service(SERVICE_NAME, Objs, self._handle)

    def _handle(self, request: ObjsRequest) -> ObjsResponse:
        if not request.ready:
            rospy.loginfo("human_node: asked to stop (ready: false); shutting down")
            threading.Timer(
                SHUTDOWN_DELAY_S, rospy.signal_shutdown, args=("ready: false received",)
            ).start()
            return ObjsResponse(ids=[])
        ids = self._chooser.all_objects() if request.all_objs else [self._chooser.one_object()]
        rospy.loginfo("human_node: order %s", ids)
        return ObjsResponse(ids=ids)


def _parse_seed(value: object) -> int | None:
    if value is None or value == "":
        return None
    try:
        return int(value)
    except (TypeError, ValueError):
        raise InvalidOrderError(f"~seed must be an integer, got {value!r}") from None


def main() -> None:
    rospy.init_node("human_node")
    seed = rospy.get_param("~seed", None)
    try:
        chooser = HumanOrder(
            load_catalog().pickable_ids,
            seed=_parse_seed(seed),
            fixed_order=parse_order(rospy.get_param("~order", None)),
        )
    except TiagoRoutineError as error:
        rospy.logfatal("human_node: bad parameter: %s", error)
        raise SystemExit(2) from error
    HumanNode(chooser)
    rospy.loginfo("human_node: %s ready (seed %s)", SERVICE_NAME, seed)
    rospy.spin()
