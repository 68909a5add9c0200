#!/usr/bin/env python3
"""Test node: injects faults into a running routine when Node A's status says it is at a given
step. ``~faults``: a list of {status: regex, delay: sim s, kill: node} or {status, delay,
camera_outage: sim s} (sim s: the fault lands at the same point of the routine however fast
the machine runs it); each fires once, at the first status that matches (in order: a fault
waits for the ones before it). Every fault it injects is logged and kept in ``~injected``
(a parameter the test reads at the end)."""

import re
import threading

import rosnode
import rospy
from std_msgs.msg import String
from std_srvs.srv import SetBool


class FaultInjector:
    def __init__(self) -> None:
        self.faults = list(rospy.get_param("~faults", []))
        self.injected: list[str] = []
        self.lock = threading.Lock()
        self.camera = rospy.ServiceProxy("/sim/set_camera", SetBool)
        rospy.Subscriber("/node_a/status", String, self.on_status, queue_size=20)

    def on_status(self, message: String) -> None:
        with self.lock:
            if not self.faults or not re.search(self.faults[0]["status"], message.data):
                return
            fault = self.faults.pop(0)
        threading.Thread(target=self.inject, args=(fault, message.data), daemon=True).start()

    def inject(self, fault: dict, status: str) -> None:
        rospy.sleep(float(fault.get("delay", 0.0)))
        if "kill" in fault:
            rosnode.kill_nodes([fault["kill"]])
            what = f"killed {fault['kill']}"
        else:
            outage = float(fault["camera_outage"])
            self.camera(False)
            rospy.sleep(outage)
            self.camera(True)
            what = f"camera frames stopped for {outage:.0f} s sim"
        self.injected.append(f"{what} at {status!r}")
        rospy.logwarn("fault_injector: %s", self.injected[-1])
        rospy.set_param("~injected", self.injected)


def main() -> None:
    rospy.init_node("fault_injector")
    FaultInjector()
    rospy.spin()


if __name__ == "__main__":
    main()
