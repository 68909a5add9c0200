#!/usr/bin/env bash
# `make run`: the whole routine headless, as fast as the machine allows, then the report.
# Called with tools/env.sh sourced. Pass-through (make run VAR=value): SEED (randomized scene),
# EXTRA (extra_points_flag, default true), ORDER (a fixed order, e.g. 3,1,2), RTF (real-time
# factor, default 0), SCENARIO, GUI, RECORD, RESULTS (default results/). Writes report.json and
# routine.png there (and cpu.json: CPU seconds by process); exits 0 only if all three objects stand on the table of their colour.
set -euo pipefail
PORT=${ROS_PORT:-11411}
export ROS_MASTER_URI="http://localhost:$PORT"
RESULTS=${RESULTS:-$TIAGO_ROUTINE_ROOT/results}
mkdir -p "$RESULTS"
LOG_DIR=$(mktemp -d /tmp/tiago_routine_run.XXXXXX)
export ROS_HOME="$LOG_DIR"
SEED=${SEED:-}
START="[0.0, 0.0, 0.0]"
if [ -n "$SEED" ]; then  # a seeded start is jittered: the operator gives it, as to AMCL
  START=$(python -c "from sim_bridge.scenario import load_scenario as l; r = l(seed=$SEED).robot; print([r.x, r.y, r.yaw])")
fi
rm -f "$RESULTS/node_a.json"
echo "[run] the routine on $ROS_MASTER_URI: scenario ${SCENARIO:-default}${SEED:+ seed $SEED}," \
  "extra part ${EXTRA:-true} (logs: $LOG_DIR/routine.log)"
roslaunch -p "$PORT" tiago_routine pickup_delivery_routine.launch \
  scenario:="${SCENARIO:-default}" seed:="$SEED" order:="${ORDER:-}" \
  extra_points_flag:="${EXTRA:-true}" real_time_factor:="${RTF:-0}" gui:="${GUI:-false}" \
  record:="${RECORD:-false}" report:="$RESULTS/node_a.json" initial_pose:="$START" \
  >"$LOG_DIR/routine.log" 2>&1 &
LAUNCH_PID=$!
cleanup() {  # SIGTERM: a background job of a script ignores SIGINT
  kill -TERM "$LAUNCH_PID" 2>/dev/null || true
  wait 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 300); do  # the report's private params need the master up
  rosparam get /run_id >/dev/null 2>&1 && break
  sleep 0.2
done
# Progress: Node A's status lines as they come.
tail -n +1 -F "$LOG_DIR/routine.log" 2>/dev/null | grep --line-buffered -a '^\[routine' &
TAIL_PID=$!
status=0
# The CPU each process of the machine used meanwhile goes to cpu.json beside the report.
python "$TIAGO_ROUTINE_ROOT/bench/cpu_by_process.py" --quiet --json "$RESULTS/cpu.json" -- \
  python -m sim_bridge.routine_report _scenario:="${SCENARIO:-default}" _seed:="$SEED" \
  _output:="$RESULTS" _node_a_report:="$RESULTS/node_a.json" || status=$?
kill "$TAIL_PID" 2>/dev/null || true
exit $status
