# Where set-up puts things; sourced by setup.sh and env.sh (one definition of each path).
# The catkin workspace lives outside the source tree: its src/tiago_routine links back to this
# repository, and a workspace inside the tree would make rosrun's `find -L` see the build
# space's copies of every script. One workspace per checkout, keyed by the checkout's path.
TR_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)
TR_VENV="$TR_ROOT/.venv"
TR_CACHE="${XDG_CACHE_HOME:-$HOME/.cache}/tiago_routine"
# .venv links to a venv shared by every checkout with the same requirements.txt (keyed by it
# and by the system Python that makes the venv): a new clone reuses the ~600 MB of packages
# instead of installing them again.
TR_VENV_SHARED="$TR_CACHE/venv-$({ cat "$TR_ROOT/requirements.txt"; /usr/bin/python3 -V; } 2>/dev/null | sha256sum | cut -c1-12)"
# TIAGO_ROUTINE_WS chooses the workspace, unless it comes from a shell sourced for another
# checkout (env.sh exports it with TIAGO_ROUTINE_ROOT): that workspace runs the other tree.
if [ "${TIAGO_ROUTINE_ROOT:-$TR_ROOT}" != "$TR_ROOT" ]; then
  unset TIAGO_ROUTINE_WS
fi
TR_WS="${TIAGO_ROUTINE_WS:-$TR_CACHE/ws-$(printf %s "$TR_ROOT" | sha256sum | cut -c1-12)}"
