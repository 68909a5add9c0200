#!/usr/bin/env python3
"""rostest helper node: keeps one core busy (a Python loop at 100 %) until shutdown, as another
program on a user's machine would. Logs the CPU seconds it took every ``~report_s`` wall s, so
a run's log shows the load was there."""

import time

import rospy

REPORT_S = 30.0


def main() -> None:
    rospy.init_node("cpu_load")
    report_s = float(rospy.get_param("~report_s", REPORT_S))
    began, next_report = time.monotonic(), time.monotonic() + report_s
    count = 0
    while not rospy.is_shutdown():
        for _ in range(100_000):  # a busy loop between the shutdown checks
            count += 1
        now = time.monotonic()
        if now >= next_report:
            cpu = time.process_time()
            rospy.loginfo("cpu_load: %.0f CPU s in %.0f wall s", cpu, now - began)
            next_report = now + report_s


if __name__ == "__main__":
    main()
