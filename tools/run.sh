#!/usr/bin/env bash
# `make run`: runs what exists of the routine, headless, and reports. Called with tools/env.sh
# sourced. Today only the human node is complete; the script says so and exits non-zero until
# the whole routine (bridge, perception, navigation, manipulation, Node A) has landed.
set -euo pipefail
PORT=${ROS_PORT:-11411}
export ROS_MASTER_URI="http://localhost:$PORT"
LOG_DIR=$(mktemp -d /tmp/tiago_routine_run.XXXXXX)
export ROS_HOME="$LOG_DIR"

echo "[run] starting the human node (roslaunch on $ROS_MASTER_URI, logs in $LOG_DIR)"
roslaunch -p "$PORT" tiago_routine human_node.launch seed:="${SEED:-}" order:="${ORDER:-}" \
  >"$LOG_DIR/roslaunch.log" 2>&1 &
LAUNCH_PID=$!
trap 'kill -INT $LAUNCH_PID 2>/dev/null; wait $LAUNCH_PID 2>/dev/null || true' EXIT

for _ in $(seq 100); do
  rosservice list 2>/dev/null | grep -qx /human_objects_srv && break
  sleep 0.2
done
echo "[run] the human node chooses the order:"
rosservice call /human_objects_srv "{ready: true, all_objs: true}"

cat <<'MSG'
[run] not there yet: the MuJoCo bridge, perception (tag detector, Node B), navigation
      (map server, localization, move_base, /navigation), manipulation (Node C) and Node A.
      The full routine runs here once they land; see README.md "Status".
MSG
exit 1
