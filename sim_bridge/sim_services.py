"""The bridge's services: the link attacher (gazebo_ros_link_attacher's) and ``/sim/*``, the
simulation's control for tests and reports (gazebo_ros's pause, step, model states, contacts;
reset and camera outages). Those that change the world answer only with the bridge's
``~enable_sim_control``."""

from __future__ import annotations

import json
import math

import rospy
from std_srvs.srv import Empty, EmptyResponse, SetBool, SetBoolResponse, Trigger, TriggerResponse

from sim_bridge.ros_messages import pose_msg, sim_stamp
from tiago_routine.srv import (
    Attach,
    AttachResponse,
    GetContacts,
    GetContactsResponse,
    GetModelState,
    GetModelStateResponse,
    SetModelState,
    SetModelStateResponse,
    StepSimulation,
    StepSimulationResponse,
)

MAX_STEP_REQUEST = 100000
MAX_MODEL_COORDINATE = 100.0  # m: a model placed further out is outside the world (physics breaks)


class SimServices:
    """Serves ``bridge``'s simulation (its ``sim``, pause state and camera switch)."""

    def __init__(self, bridge) -> None:
        self.bridge = bridge
        rospy.Service("/link_attacher_node/attach", Attach, self.on_attach)
        rospy.Service("/link_attacher_node/detach", Attach, self.on_detach)
        rospy.Service("/sim/pause", Empty, self.on_pause)
        rospy.Service("/sim/unpause", Empty, self.on_unpause)
        rospy.Service("/sim/step", StepSimulation, self.on_step)
        rospy.Service("/sim/info", Trigger, self.on_info)
        rospy.Service("/sim/get_model_state", GetModelState, self.on_get_model_state)
        rospy.Service("/sim/get_contacts", GetContacts, self.on_get_contacts)
        rospy.Service("/sim/set_model_state", SetModelState, self.on_set_model_state)
        rospy.Service("/sim/reset", Trigger, self.on_reset)
        rospy.Service("/sim/set_camera", SetBool, self.on_set_camera)

    def on_attach(self, request) -> AttachResponse:
        hold = (
            self.bridge.slipping_grasps <= 0
        )  # the scenario's fault: answered as done, not welded
        ok, reason = self.bridge.sim.attach(
            request.model_name_1,
            request.link_name_1,
            request.model_name_2,
            request.link_name_2,
            hold=hold,
        )
        self.bridge.slipping_grasps -= int(ok and not hold)
        (rospy.loginfo if ok and hold else rospy.logwarn)("attach: %s", reason)
        return AttachResponse(ok=ok)

    def on_detach(self, request) -> AttachResponse:
        ok, reason = self.bridge.sim.detach(
            request.model_name_1, request.link_name_1, request.model_name_2, request.link_name_2
        )
        (rospy.loginfo if ok else rospy.logwarn)("detach: %s", reason)
        return AttachResponse(ok=ok)

    def on_pause(self, _request) -> EmptyResponse:
        self.bridge.paused = True
        return EmptyResponse()

    def on_unpause(self, _request) -> EmptyResponse:
        self.bridge.paused = False
        return EmptyResponse()

    def on_step(self, request) -> StepSimulationResponse:
        if not self.bridge.paused:
            return StepSimulationResponse(success=False, message="not paused: call /sim/pause")
        if not 0 < request.steps <= MAX_STEP_REQUEST:
            return StepSimulationResponse(
                success=False, message=f"steps must be 1..{MAX_STEP_REQUEST}"
            )
        self.bridge.pending_steps += request.steps
        return StepSimulationResponse(success=True, message=f"{request.steps} steps queued")

    def on_info(self, _request) -> TriggerResponse:
        scenario = self.bridge.world.scenario
        info = {
            "scenario": scenario.name,
            "seed": scenario.seed,
            "sim_time": self.bridge.sim.time,
            "real_time_factor_target": self.bridge.rtf_target,
            "real_time_factor": self.bridge.measured_rtf,
            "paused": self.bridge.paused,
            "gl_renderer": self.bridge.gl_renderer,
            "camera": self.bridge.camera_on,
            "models": self.bridge.sim.model_names(),
        }
        return TriggerResponse(success=True, message=json.dumps(info))

    def on_get_model_state(self, request) -> GetModelStateResponse:
        response = GetModelStateResponse()
        response.header.stamp = sim_stamp(self.bridge.sim.time)
        response.header.frame_id = request.relative_entity_name or "world"
        if request.relative_entity_name not in ("", "world", "map"):
            response.status_message = "only the world frame is supported ('', 'world', 'map')"
            return response
        try:
            position, quaternion, linear, angular = self.bridge.sim.model_pose(request.model_name)
        except KeyError as error:
            response.status_message = str(error)
            return response
        response.pose = pose_msg(position, quaternion)
        response.twist.linear.x, response.twist.linear.y, response.twist.linear.z = linear
        response.twist.angular.x, response.twist.angular.y, response.twist.angular.z = angular
        response.success = True
        response.status_message = "ok"
        return response

    def on_get_contacts(self, request) -> GetContactsResponse:
        with self.bridge.sim.lock:
            log = sorted(self.bridge.sim.contacts.items())
            if request.clear:
                self.bridge.sim.contacts.clear()
        response = GetContactsResponse()
        for (ours, theirs), record in log:
            response.robot_bodies.append(ours)
            response.other_bodies.append(theirs)
            response.first_times.append(record.first)
            response.last_times.append(record.last)
            response.steps.append(record.steps)
        return response

    def on_set_model_state(self, request) -> SetModelStateResponse:
        if not self.bridge.sim_control:
            return SetModelStateResponse(False, "sim control is off (~enable_sim_control)")
        state = request.model_state
        if state.reference_frame not in ("", "world", "map"):
            return SetModelStateResponse(False, "only the world frame is supported")
        p, q = state.pose.position, state.pose.orientation
        values = [p.x, p.y, p.z, q.w, q.x, q.y, q.z]
        norm = math.sqrt(q.w**2 + q.x**2 + q.y**2 + q.z**2)
        if not all(math.isfinite(v) for v in values) or norm < 1e-9:
            return SetModelStateResponse(False, f"invalid pose {values}")
        if max(abs(p.x), abs(p.y), abs(p.z)) > MAX_MODEL_COORDINATE:
            return SetModelStateResponse(
                False,
                f"position {[p.x, p.y, p.z]} beyond {MAX_MODEL_COORDINATE} m: outside the world",
            )
        try:
            self.bridge.sim.set_model_pose(
                state.model_name, (p.x, p.y, p.z), (q.w / norm, q.x / norm, q.y / norm, q.z / norm)
            )
        except KeyError as error:
            return SetModelStateResponse(False, str(error))
        return SetModelStateResponse(True, f"{state.model_name} moved")

    def on_reset(self, _request) -> TriggerResponse:
        if not self.bridge.sim_control:
            return TriggerResponse(False, "sim control is off (~enable_sim_control)")
        self.bridge.sim.reset()
        return TriggerResponse(True, "scene reset to the scenario; sim time keeps running")

    def on_set_camera(self, request) -> SetBoolResponse:
        """A camera outage for fault tests: false stops the frames, true brings them back."""
        if not self.bridge.sim_control:
            return SetBoolResponse(False, "sim control is off (~enable_sim_control)")
        if not self.bridge.camera_on:
            return SetBoolResponse(False, "the camera is off (~camera)")
        self.bridge.camera_stopped = not request.data
        rospy.logwarn(
            "sim_bridge: camera frames %s", "stopped" if self.bridge.camera_stopped else "on"
        )
        return SetBoolResponse(
            True, f"camera frames {'stopped' if self.bridge.camera_stopped else 'on'}"
        )
