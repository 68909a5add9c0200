"""Benchmark of the sim_bridge node on a real roscore: achieved real-time factor at
real_time_factor 0 with and without the camera subscribed, camera frames per wall second, CPU
seconds per sim second of the bridge and of robot_state_publisher, the bridge's peak memory,
and the cmd_vel-to-motion latency in sim time. A /tf subscriber stands in for the stack's tf
listeners (every node has one), so the frame tree's publishing costs what it costs in a run.
Prints the figures.

    python bench/bench_bridge.py [--seconds 15] [--json FILE]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

from cpu_by_process import cpu_seconds as process_cpu_seconds
from results_file import write_results
from ros_launch import launched

BRIDGE_PATTERN = "tiago_routine/.*sim_bridge|scripts/sim_bridge"
STATE_PUBLISHER_PATTERN = "robot_state_publisher/robot_state_publisher"


def pid_of(pattern: str) -> int | None:
    out = subprocess.run(
        ["pgrep", "-f", pattern], capture_output=True, text=True, check=False
    ).stdout.split()
    return int(out[0]) if out else None


def cpu_seconds(pid: int | None) -> float:
    """User + system CPU seconds of a process and its waited-for children (0 if none)."""
    return (process_cpu_seconds(pid, children=True) or 0.0) if pid is not None else 0.0


def peak_rss_mb(pid: int) -> float:
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def measure(seconds: float, camera: bool) -> dict:
    import rospy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import Image, LaserScan
    from tf2_msgs.msg import TFMessage

    counts = {"rgb": 0, "depth": 0, "scan": 0}
    subscribers = [
        rospy.Subscriber(
            "/scan",
            LaserScan,
            lambda _: counts.__setitem__("scan", counts["scan"] + 1),
            queue_size=1,
        ),
        rospy.Subscriber("/tf", TFMessage, lambda _: None, queue_size=100),
    ]
    if camera:
        subscribers += [
            rospy.Subscriber(
                "/xtion/rgb/image_raw",
                Image,
                lambda _: counts.__setitem__("rgb", counts["rgb"] + 1),
                queue_size=1,
                buff_size=2**24,
            ),
            rospy.Subscriber(
                "/xtion/depth_registered/image_raw",
                Image,
                lambda _: counts.__setitem__("depth", counts["depth"] + 1),
                queue_size=1,
                buff_size=2**24,
            ),
        ]
    time.sleep(2.0)
    counts.update(rgb=0, depth=0, scan=0)
    pids = {"bridge": pid_of(BRIDGE_PATTERN), "state_publisher": pid_of(STATE_PUBLISHER_PATTERN)}
    cpu_start = {name: cpu_seconds(pid) for name, pid in pids.items()}
    sim_start, wall_start = rospy.get_time(), time.monotonic()
    time.sleep(seconds)
    sim_elapsed, wall_elapsed = rospy.get_time() - sim_start, time.monotonic() - wall_start
    cpu = {name: cpu_seconds(pid) - cpu_start[name] for name, pid in pids.items()}
    for subscriber in subscribers:
        subscriber.unregister()
    figures = {
        "rtf": sim_elapsed / wall_elapsed,
        "camera_fps_wall": counts["rgb"] / wall_elapsed,
        "scan_hz_sim": counts["scan"] / sim_elapsed,
        "bridge_cpu_s_per_sim_s": cpu["bridge"] / sim_elapsed,
        "state_publisher_cpu_s_per_sim_s": cpu["state_publisher"] / sim_elapsed,
    }
    # cmd_vel to motion: stamp a command, wait for odometry that moves.
    publisher = rospy.Publisher("/mobile_base_controller/cmd_vel", Twist, queue_size=1)
    time.sleep(0.5)
    twist = Twist()
    twist.linear.x = 0.2
    sent = rospy.get_time()
    publisher.publish(twist)
    deadline = time.monotonic() + 10.0
    latency = float("nan")
    while time.monotonic() < deadline:
        odom = rospy.wait_for_message("/mobile_base_controller/odom", Odometry, timeout=5.0)
        if odom.twist.twist.linear.x > 0.01:
            latency = odom.header.stamp.to_sec() - sent
            break
    figures["cmd_vel_latency_sim_s"] = latency
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    results = {}
    with launched("tiago_routine", "sim.launch", "real_time_factor:=0"):
        import rospy
        from rosgraph_msgs.msg import Clock

        rospy.init_node("bench_bridge", anonymous=True, disable_signals=True)
        rospy.wait_for_message("/clock", Clock, timeout=60.0)
        results["laser_only"] = measure(args.seconds, camera=False)
        results["camera_depth_laser"] = measure(args.seconds, camera=True)
        pid = pid_of(BRIDGE_PATTERN)
        results["bridge_peak_rss_mb"] = peak_rss_mb(pid) if pid else float("nan")
    for key, value in results.items():
        if isinstance(value, dict):
            for name, figure in value.items():
                print(f"{key:20s} {name:24s} {figure:.3f}")
        else:
            print(f"{key:45s} {value:.1f}")
    if args.json:
        write_results(args.json, results)
    sys.exit(0)


if __name__ == "__main__":
    main()
