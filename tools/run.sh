#!/usr/bin/env bash
# `make run`: runs what exists of the routine, headless, and reports. Called with tools/env.sh
# sourced. Today: the MuJoCo bridge and the human node. The script says what is missing and
# exits non-zero until the whole routine (Node A, which ties the parts together) lands.
set -euo pipefail
PORT=${ROS_PORT:-11411}
export ROS_MASTER_URI="http://localhost:$PORT"
RESULTS="$TIAGO_ROUTINE_ROOT/results"
mkdir -p "$RESULTS"
LOG_DIR=$(mktemp -d /tmp/tiago_routine_run.XXXXXX)
export ROS_HOME="$LOG_DIR"

echo "[run] starting the simulator bridge and the human node on $ROS_MASTER_URI (logs: $LOG_DIR)"
roslaunch -p "$PORT" tiago_routine sim.launch real_time_factor:=0 seed:="${SEED:-}" \
  >"$LOG_DIR/sim.log" 2>&1 &
SIM_PID=$!
HUMAN_PID=""
cleanup() {  # SIGTERM: a background job of a script ignores SIGINT
  kill -TERM $HUMAN_PID "$SIM_PID" 2>/dev/null || true
  wait 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 150); do
  rosservice list 2>/dev/null | grep -qx /sim/info && break
  sleep 0.2
done
rosrun tiago_routine human_node _seed:="${SEED:-}" _order:="${ORDER:-}" >"$LOG_DIR/human.log" 2>&1 &
HUMAN_PID=$!
for _ in $(seq 100); do
  rosservice list 2>/dev/null | grep -qx /human_objects_srv && break
  sleep 0.2
done
echo "[run] the human node chooses the order:"
rosservice call /human_objects_srv "{ready: true, all_objs: true}"
python - "$RESULTS/camera.png" <<'PY'
import json
import sys

import cv2
import numpy as np
import rospy
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

rospy.init_node("run_report", anonymous=True)
info = json.loads(rospy.ServiceProxy("/sim/info", Trigger)().message)
print("[run] the simulator says:")
for key, value in info.items():
    print(f"      {key}: {value}")
image = rospy.wait_for_message("/xtion/rgb/image_raw", Image, timeout=60)
pixels = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3)
cv2.imwrite(sys.argv[1], cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR))
print(f"[run] head camera frame at sim time {image.header.stamp.to_sec():.2f} s -> {sys.argv[1]}")
PY

cat <<'MSG'
[run] not there yet: Node A, which runs the routine. Its parts exist and each has its launch
      and rostest: perception (perception.launch, /detected_objects), navigation
      (navigation.launch, /navigation), manipulation (manipulation.launch,
      /object_manipulation); see README.md "Status".
MSG
exit 1
