"""Process ids of running ROS nodes, for the tests that kill nodes or check that none died
(a node that crashed and was respawned has a new pid)."""

import xmlrpc.client

import rosgraph
import rosnode
import rospy


def node_pid(node: str) -> int | None:
    """``node``'s process id, or None if it is not running."""
    try:
        uri = rosgraph.Master(rospy.get_name()).lookupNode(node)
        return xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())[2]
    except (rosgraph.MasterError, OSError):
        return None


def node_pids() -> dict[str, int]:
    """Every other running node's process id."""
    pids = {node: node_pid(node) for node in rosnode.get_node_names() if node != rospy.get_name()}
    return {node: pid for node, pid in pids.items() if pid is not None}
