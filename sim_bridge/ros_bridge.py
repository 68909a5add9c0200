"""SimBridge: TIAGo's ROS 1 interface on the MuJoCo simulation (the gazebo_ros stand-in).

Offers what a Gazebo TIAGo offers: ``/clock`` from MuJoCo's time, ``/joint_states`` (the
links' tf is robot_state_publisher's, from the URDF, as on the real robot), odom ->
base_footprint on ``/tf``, ``/scan``, the Xtion's RGB, depth, a decimated depth (for the
costmap) and their camera_info, the base's
odometry and ``cmd_vel``, FollowJointTrajectory controllers for arm, torso, head and gripper,
the link attacher, and (for tests and reports, with ``~enable_sim_control``)
pause/step/reset, ground truth and camera outages (``/sim/set_camera``). Physics runs in the
main loop and never waits for the camera, which renders a copy of the state in a child
process (MuJoCo's calls hold the GIL, so a rendering thread would stall physics for every
frame).

Parameters (private): scenario, seed, real_time_factor (1.0; 0 = as fast as possible), camera
(bool), camera_sync (bool: physics waits for the camera's due frames), base_sync (bool, true:
physics waits for the next cmd_vel while the base drives, as a lockstep simulator waits for
its controllers; a loaded machine otherwise runs the base for 0.25 s sim on one stale command
at real_time_factor 0, and it overshot a goal into a table), base_sync_timeout (wall s it
waits for that command, 1.0: a busy machine may run a controller cycle late), camera_rate,
laser_rate, joint_state_rate, tf_rate (sim Hz), depth_decimation (4: the decimated depth's
width and height are the full frame's divided by it), clock_steps (physics steps per /clock
message), noise (bool: laser noise as the scenario says, or none), enable_sim_control (bool).
"""

from __future__ import annotations

import math
import os
import threading
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry as OdometryMsg
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, LaserScan
from tf2_msgs.msg import TFMessage

from sim_bridge.controller_server import ControllerServer
from sim_bridge.pacer import Pacer
from sim_bridge.render_process import start_renderer
from sim_bridge.ros_messages import (
    camera_info_msg,
    image_msg,
    pose_msg,
    sim_stamp,
    transform_msg,
)
from sim_bridge.scenario import load_scenario
from sim_bridge.sim_services import SimServices
from sim_bridge.simulation import Simulation
from sim_bridge.tiago import robot_description_xml
from sim_bridge.world import build_world
from tiago_routine.adapters.direct_publisher import direct_publisher
from tiago_routine.msg import (
    ModelStates,
)
from tiago_routine.util.names import (
    CAMERA_FRAME,
    CMD_VEL_TOPIC,
    DECIMATED_DEPTH_INFO_TOPIC,
    DECIMATED_DEPTH_TOPIC,
    DEPTH_INFO_TOPIC,
    DEPTH_TOPIC,
    LASER_FRAME,
    ODOM_TOPIC,
    RGB_INFO_TOPIC,
    RGB_TOPIC,
    SCAN_TOPIC,
)

CAMERA_SYNC_TIMEOUT_S = 2.0  # wall s physics waits for a due frame with ~camera_sync
CAMERA_START_ATTEMPTS = 3  # a render process that dies on its way up is started this often
CAMERA_RESTARTS = 3  # and one that dies while running is started again this often a run
# With ~base_sync, physics runs at most this (sim s: two of move_base's 20 Hz periods) past the
# last cmd_vel while the base drives, then waits ~base_sync_timeout (wall s) for the next one;
# a controller later than that is not waited for again until it commands again.
BASE_SYNC_S = 0.1
BASE_SYNC_TIMEOUT_S = 1.0
DEPTH_RANGE = (0.3, 8.0)  # the Xtion's, m; outside it depth reads NaN


def _own_the_clock() -> None:
    """The bridge is the clock: rather than receive its own /clock (rospy subscribes when
    /use_sim_time is set, costing a deserialization per tick), it sets rospy's sim time
    directly as it publishes."""
    from rospy.impl import simtime

    if simtime._clock_sub is not None:
        simtime._clock_sub.unregister()
        simtime._clock_sub = None


class SimBridge:
    """Wires a Simulation to ROS; ``run`` is the physics loop."""

    def __init__(self) -> None:
        seed = rospy.get_param("~seed", "")
        seed = None if seed in ("", None) else int(seed)
        scenario = load_scenario(rospy.get_param("~scenario", "default"), seed=seed)
        start = time.perf_counter()
        self.world = build_world(scenario)
        rospy.loginfo(
            "sim_bridge: scenario %s built in %.2f s", scenario.name, time.perf_counter() - start
        )
        self.sim = Simulation(self.world, seed=seed)
        if not rospy.get_param("~noise", True):
            self.sim.laser_noise = 0.0
        self.rtf_target = float(rospy.get_param("~real_time_factor", 1.0))
        self.clock_steps = max(1, int(rospy.get_param("~clock_steps", 10)))
        self.periods = {
            "joint_states": 1.0 / float(rospy.get_param("~joint_state_rate", 50.0)),
            "tf": 1.0 / float(rospy.get_param("~tf_rate", 50.0)),
            "scan": 1.0 / float(rospy.get_param("~laser_rate", 10.0)),
            "camera": 1.0 / float(rospy.get_param("~camera_rate", 10.0)),
            "model_states": 0.1,
        }
        self.next_due = dict.fromkeys(self.periods, 0.0)
        self.camera_on = bool(rospy.get_param("~camera", scenario.camera))
        self.slipping_grasps = scenario.slipping_grasps
        self.camera_sync = bool(rospy.get_param("~camera_sync", False))
        self.base_sync = bool(rospy.get_param("~base_sync", True))
        self.base_sync_timeout = float(rospy.get_param("~base_sync_timeout", BASE_SYNC_TIMEOUT_S))
        self._commanded = threading.Event()
        self._late_command = None  # the last cmd_vel's time, when waiting after it timed out
        self.paused = False
        self.pending_steps = 0
        rospy.set_param("/robot_description_mjcf", robot_description_xml())

        _own_the_clock()
        self.clock_pub = direct_publisher("/clock", Clock)
        self.joint_pub = direct_publisher("/joint_states", JointState)
        self.tf_pub = direct_publisher("/tf", TFMessage)
        self.scan_pub = rospy.Publisher(SCAN_TOPIC, LaserScan, queue_size=5)
        self.odom_pub = direct_publisher(ODOM_TOPIC, OdometryMsg)
        # Ground truth of base_footprint in the map, stamped (gazebo_ros_p3d's role): for tests
        # and benchmarks that compare an estimate with the truth at the same instant.
        self.truth_pub = rospy.Publisher("/sim/base_pose_ground_truth", OdometryMsg, queue_size=5)
        self.model_states_pub = rospy.Publisher("/sim/model_states", ModelStates, queue_size=2)
        self.diagnostics_pub = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=2)
        self.depth_decimation = int(rospy.get_param("~depth_decimation", 4))
        # Each image stream beside its camera_info.
        self.camera_publishers = {
            stream: (
                rospy.Publisher(image, Image, queue_size=2),
                rospy.Publisher(info, CameraInfo, queue_size=2),
            )
            for stream, image, info in (
                ("rgb", RGB_TOPIC, RGB_INFO_TOPIC),
                ("depth", DEPTH_TOPIC, DEPTH_INFO_TOPIC),
                ("depth_decimated", DECIMATED_DEPTH_TOPIC, DECIMATED_DEPTH_INFO_TOPIC),
            )
        }
        self.camera = None
        self.gl_renderer = "camera off"
        self.camera_restarts = CAMERA_RESTARTS
        if self.camera_on:
            rospy.on_shutdown(lambda: self.camera and self.camera.close())
            self._start_camera()
        rospy.Subscriber(CMD_VEL_TOPIC, Twist, self.on_cmd_vel, queue_size=5)
        self.controllers = [ControllerServer(self, n) for n in self.sim.controllers]
        self.sim_control = bool(rospy.get_param("~enable_sim_control", False))
        self.camera_stopped = False  # a camera outage (/sim/set_camera false): no frames
        self.services = SimServices(self)
        self.measured_rtf = 0.0
        self.step_seconds = 0.0
        self.viewer = self._open_viewer() if rospy.get_param("~gui", False) else None

    def _open_viewer(self):
        """MuJoCo's passive viewer when a display exists; headless (with a warning) otherwise."""
        if not os.environ.get("DISPLAY"):
            rospy.logwarn("sim_bridge: gui requested but no DISPLAY; running headless")
            return None
        import mujoco.viewer

        return mujoco.viewer.launch_passive(self.sim.model, self.sim.data)

    # --- callbacks ---------------------------------------------------------------------------
    def on_cmd_vel(self, twist: Twist) -> None:
        self.sim.drive.command(twist.linear.x, twist.angular.z, self.sim.time)
        self._commanded.set()

    def _wait_for_base_command(self) -> None:
        """~base_sync: while the base drives, physics does not run ahead of its controller."""
        drive = self.sim.drive
        age = drive.command_age(self.sim.time)
        last = drive.last_command_time
        if age is None or age < BASE_SYNC_S or last == self._late_command:
            return
        self._commanded.clear()
        if drive.last_command_time != last:  # one came meanwhile
            return
        if not self._commanded.wait(self.base_sync_timeout):
            self._late_command = last
            rospy.logwarn_throttle(
                10.0,
                "sim_bridge: no cmd_vel for %.2f s sim (%.1f s wall) while the base drives; "
                "physics goes on without it",
                age, self.base_sync_timeout,
            )  # fmt: skip

    # --- publishing ----------------------------------------------------------------------------
    def _due(self, name: str, now: float) -> bool:
        if now + 1e-9 < self.next_due[name]:
            return False
        self.next_due[name] = max(self.next_due[name] + self.periods[name], now)
        return True

    def publish_due(self) -> None:
        now = self.sim.time
        stamp = sim_stamp(now)
        rospy.rostime._set_rostime(stamp)  # this node's own clock (see _own_the_clock)
        self.clock_pub.publish(Clock(clock=stamp))
        if self._due("joint_states", now):
            names, positions, velocities, efforts = self.sim.joint_state()
            message = JointState(
                name=names,
                position=positions.tolist(),
                velocity=velocities.tolist(),
                effort=efforts.tolist(),
            )
            message.header.stamp = stamp
            self.joint_pub.publish(message)
        if self._due("tf", now):
            self._publish_tf_and_odom(stamp)
        if self._due("scan", now):
            self._publish_scan(stamp)
        if self._due("model_states", now) and self.model_states_pub.get_num_connections():
            self._publish_model_states()
        if self.camera_on and not self.camera_stopped:
            self._camera_frames(now)

    def _start_camera(self) -> None:
        self.camera, failures = start_renderer(
            self.sim.model, self.depth_decimation, CAMERA_START_ATTEMPTS
        )
        for failure in failures:
            rospy.logwarn("sim_bridge: the camera renderer did not start (%s)", failure)
        if self.camera is None:
            rospy.logerr("sim_bridge: no camera renderer (EGL missing?); running without a camera")
            self.camera_on, self.gl_renderer = False, "failed"
            return
        self.gl_renderer = self.camera.gl_renderer
        software = any(name in self.gl_renderer for name in ("llvmpipe", "softpipe"))
        (rospy.logwarn if software else rospy.loginfo)(
            "sim_bridge: camera renders with %s%s",
            self.gl_renderer,
            " (software rendering: slow)" if software else "",
        )
        full = camera_info_msg(
            self.camera.intrinsics, self.camera.width, self.camera.height, CAMERA_FRAME
        )
        decimated = camera_info_msg(
            self.camera.decimated_intrinsics, *self.camera.decimated_size, CAMERA_FRAME
        )
        self.camera_info = {"rgb": full, "depth": full, "depth_decimated": decimated}

    def _camera_frames(self, now: float) -> None:
        """Publish a finished frame; hand the renderer a new state when one is due, to render
        the images someone subscribes to (camera_info alone is published without rendering).
        With ``~camera_sync`` physics waits for a frame that is due (the camera keeps its rate
        in sim time, the real-time factor drops to what the renderer allows while subscribed);
        without it a busy renderer delays the next frame instead."""
        if self.camera.exitcode is not None:  # the renderer died: a camera driver respawned
            if not rospy.is_shutdown():  # else the shutdown hook stopped it
                self._restart_camera()
            return
        wanted = [
            stream
            for stream, (image, _) in self.camera_publishers.items()
            if image.get_num_connections()
        ]
        due = now + 1e-9 >= self.next_due["camera"]
        render = due and bool(wanted)
        if render and self.camera_sync and not self.camera.wait_done(CAMERA_SYNC_TIMEOUT_S):
            rospy.logwarn_throttle(10.0, "sim_bridge: camera frame late; not waiting longer")
        frame = self.camera.collect()
        if frame is not None:
            sim_time, images = frame
            stamp = sim_stamp(sim_time)
            for stream, array in images.items():
                if stream == "rgb":
                    message = image_msg(array, "rgb8", stamp, CAMERA_FRAME)
                else:
                    array[(array < DEPTH_RANGE[0]) | (array > DEPTH_RANGE[1])] = np.nan
                    message = image_msg(array, "32FC1", stamp, CAMERA_FRAME)
                self.camera_publishers[stream][0].publish(message)
            self._publish_camera_info(stamp)
        if render:
            with self.sim.lock:
                if self.camera.submit(self.sim.data, wanted):
                    self._due("camera", now)
        elif due and self._due("camera", now):
            self._publish_camera_info(sim_stamp(now))

    def _restart_camera(self) -> None:
        rospy.logerr("sim_bridge: the camera renderer died (exit code %s)", self.camera.exitcode)
        self.camera.close()
        self.camera_restarts -= 1
        if self.camera_restarts >= 0:
            self._start_camera()
        else:
            self.camera, self.camera_on, self.gl_renderer = None, False, "failed"

    def _publish_camera_info(self, stamp) -> None:
        """Every stream's camera_info, rendered or not (as a driver does)."""
        for stream, (_, info) in self.camera_publishers.items():
            message = self.camera_info[stream]
            message.header.stamp = stamp
            info.publish(message)

    def _publish_tf_and_odom(self, stamp) -> None:
        odometry = self.sim.odometry
        half = odometry.yaw / 2.0
        quaternion = (math.cos(half), 0.0, 0.0, math.sin(half))
        position = (odometry.x, odometry.y, 0.0)
        base = transform_msg("odom", "base_footprint", position, quaternion, stamp)
        self.tf_pub.publish(TFMessage(transforms=[base]))
        message = OdometryMsg()
        message.header.stamp = stamp
        message.header.frame_id = "odom"
        message.child_frame_id = "base_footprint"
        message.pose.pose = pose_msg((odometry.x, odometry.y, 0.0), quaternion)
        message.twist.twist.linear.x = odometry.linear
        message.twist.twist.angular.z = odometry.angular
        self.odom_pub.publish(message)
        if self.truth_pub.get_num_connections():
            x, y, yaw = self.sim.base_pose()
            truth = OdometryMsg()
            truth.header.stamp, truth.header.frame_id = stamp, "map"
            truth.child_frame_id = "base_footprint"
            truth.pose.pose = pose_msg(
                (x, y, 0.0), (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
            )
            self.truth_pub.publish(truth)

    def _publish_scan(self, stamp) -> None:
        spec = self.sim.laser.spec
        ranges = self.sim.scan()
        message = LaserScan()
        message.header.stamp = stamp
        message.header.frame_id = LASER_FRAME
        message.angle_min, message.angle_max = spec.angle_min, spec.angle_max
        message.angle_increment = spec.angle_increment
        message.scan_time = 1.0 / spec.rate_hz
        # All beams are cast at one instant in the simulation.
        message.time_increment = 0.0
        message.range_min, message.range_max = spec.range_min, spec.range_max
        message.ranges = ranges.tolist()
        self.scan_pub.publish(message)

    def _publish_model_states(self) -> None:
        message = ModelStates()
        for name in self.sim.model_names():
            position, quaternion, linear, angular = self.sim.model_pose(name)
            message.name.append(name)
            message.pose.append(pose_msg(position, quaternion))
            twist = Twist()
            twist.linear.x, twist.linear.y, twist.linear.z = linear
            twist.angular.x, twist.angular.y, twist.angular.z = angular
            message.twist.append(twist)
        self.model_states_pub.publish(message)

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus(
            name="sim_bridge", hardware_id="mujoco", level=DiagnosticStatus.OK, message="running"
        )
        values = {
            "real_time_factor": f"{self.measured_rtf:.2f}",
            "real_time_factor_target": str(self.rtf_target),
            "physics_step_us": f"{self.step_seconds * 1e6:.1f}",
            "camera_render_ms": f"{self.camera.render_seconds * 1e3:.1f}" if self.camera else "off",
            "camera_frames": str(self.camera.frames if self.camera else 0),
            "gl_renderer": self.gl_renderer,
            "paused": str(self.paused),
        }
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = sim_stamp(self.sim.time)
        self.diagnostics_pub.publish(array)

    # --- the physics loop ------------------------------------------------------------------------
    def run(self) -> None:
        self.publish_due()
        pacer = Pacer(self.rtf_target, self.sim.time, time.perf_counter())
        step_time, step_count = 0.0, 0
        while not rospy.is_shutdown():
            if self.paused and self.pending_steps <= 0:
                time.sleep(0.01)
                pacer.restart(self.sim.time, time.perf_counter())
                continue
            steps = self.clock_steps
            if self.paused:
                steps = min(steps, self.pending_steps)
                self.pending_steps -= steps
            if self.base_sync and not self.paused:
                self._wait_for_base_command()
            start = time.perf_counter()
            self.sim.step(steps)
            step_time += time.perf_counter() - start
            step_count += steps
            self.publish_due()
            wall_now = time.perf_counter()
            if pacer.measure(self.sim.time, wall_now):
                self.measured_rtf = pacer.measured
                self.step_seconds = step_time / max(step_count, 1)
                step_time, step_count = 0.0, 0
                self._publish_diagnostics()
            if not self.paused and (delay := pacer.delay(self.sim.time, wall_now)) > 0:
                time.sleep(delay)
            if self.viewer is not None and self.viewer.is_running():
                with self.sim.lock:
                    self.viewer.sync()


def main() -> None:
    rospy.init_node("sim_bridge", disable_signals=False)
    if not rospy.get_param("/use_sim_time", False):
        rospy.logfatal(
            "sim_bridge: /use_sim_time is not true; set it before any node starts "
            '(<param name="/use_sim_time" value="true"/> in the launch file)'
        )
        raise SystemExit(1)
    try:
        bridge = SimBridge()
    except Exception as error:  # a bad scenario or parameter: say why and stop
        rospy.logfatal("sim_bridge: cannot start: %s", error)
        raise SystemExit(1) from error
    rospy.loginfo("sim_bridge: running at real_time_factor %s", bridge.rtf_target)
    try:
        bridge.run()
    except rospy.ROSException:
        if not rospy.is_shutdown():
            raise
        # Shut down between the loop's check and a publish: the topics are closed already.
