# Source this file (bash) to use tiago_routine from a shell:  source tools/env.sh
# It activates the project's venv and the catkin devel space, and keeps ROS on loopback.
# To run across machines, set ROS_HOSTNAME (or ROS_IP) and ROS_MASTER_URI after sourcing.
source "$(dirname "${BASH_SOURCE[0]:-$0}")/paths.sh"
if [ ! -f "$TR_WS/devel/setup.bash" ] || [ ! -x "$TR_VENV/bin/python" ]; then
  echo "tiago_routine is not set up yet: run 'make setup' in $TR_ROOT" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$TR_WS/devel/setup.bash"
export VIRTUAL_ENV="$TR_VENV"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export ROS_HOSTNAME="${ROS_HOSTNAME:-localhost}"
export ROS_MASTER_URI="${ROS_MASTER_URI:-http://localhost:11311}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}"
export TIAGO_ROUTINE_ROOT="$TR_ROOT" TIAGO_ROUTINE_WS="$TR_WS"
unset TR_ROOT TR_VENV TR_VENV_SHARED TR_CACHE TR_WS
