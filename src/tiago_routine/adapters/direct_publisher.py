"""Publishers that write to their subscribers' sockets from the caller's thread, for small
messages published at a high rate to every node: the bridge's clock, tf, joint states and
odometry from its physics loop, localization's map -> odom from its timer, move_base's cmd_vel
from its control loop."""

from __future__ import annotations

import warnings

import rospy

SEND_TIMEOUT_S = 2.0  # wall s a direct publisher waits on one subscriber's full socket


class _SendTimeout(rospy.SubscribeListener):
    """A subscriber whose socket stays full this long is dropped (it reconnects, as rospy's
    subscribers do), rather than holding up the loop that writes to it."""

    def __init__(self) -> None:
        self.publisher: rospy.Publisher | None = None

    def peer_subscribe(self, topic_name, topic_publish, peer_publish) -> None:
        for connection in self.publisher.impl.connections if self.publisher else ():
            if getattr(connection, "socket", None) is not None:
                connection.socket.settimeout(SEND_TIMEOUT_S)


def direct_publisher(topic: str, message_type) -> rospy.Publisher:
    """A publisher that writes to each subscriber's socket from the caller's thread. rospy's
    queued publisher hands every message to one thread a subscriber and yields the GIL to it
    (``time.sleep(0)``): for small messages published many times a second to every node that
    hand-over costs more than the write."""
    listener = _SendTimeout()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # rospy warns of a publisher without a queue_size
        listener.publisher = rospy.Publisher(
            topic, message_type, subscriber_listener=listener, queue_size=None
        )
    return listener.publisher
