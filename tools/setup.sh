#!/usr/bin/env bash
# One-command set-up of tiago_routine on Debian 12: apt packages, the Python venv, the catkin
# workspace. Idempotent: every step is skipped when its inputs have not changed since it last
# succeeded (stamps in the workspace's stamps/), so a second run takes a second or two.
#
#   tools/setup.sh            set up whatever is missing
#   FORCE=1 tools/setup.sh    redo every step
set -euo pipefail
shopt -s nullglob

source "$(dirname "${BASH_SOURCE[0]}")/paths.sh"
ROOT=$TR_ROOT VENV=$TR_VENV VENV_SHARED=$TR_VENV_SHARED WS=$TR_WS
STAMPS="$WS/stamps"
APT_LIST="$ROOT/deps/apt.txt"
SYSTEM_PYTHON=/usr/bin/python3

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] error: %s\n' "$*" >&2; exit 1; }
# step_is_current NAME FILES... : true when FILES (names and contents) hash to what the stamp of
# NAME recorded.
files_hash() {
  local f
  for f in "$@"; do [ -f "$f" ] && { printf '%s\n' "$f"; cat "$f"; }; done | sha256sum | cut -d' ' -f1
}
step_is_current() {
  local name=$1; shift
  [ -z "${FORCE:-}" ] && [ -f "$STAMPS/$name" ] && [ "$(cat "$STAMPS/$name")" = "$(files_hash "$@")" ]
}
mark_done() { local name=$1; shift; mkdir -p "$STAMPS"; files_hash "$@" >"$STAMPS/$name"; }

# --- 1. Debian packages -----------------------------------------------------------------------
command -v apt-get >/dev/null && command -v dpkg-query >/dev/null ||
  die "apt-get/dpkg not found: tiago_routine needs Debian 12 (bookworm) with its ROS 1 packages."
if [ -r /etc/os-release ]; then
  . /etc/os-release
  [ "${ID:-}" = debian ] && [ "${VERSION_ID:-}" = 12 ] ||
    say "warning: this is ${PRETTY_NAME:-an unknown system}; tiago_routine is made for Debian 12."
fi
mapfile -t APT_PACKAGES < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$APT_LIST" | grep -v '^$')
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$pkg" 2>/dev/null || true)
  [ "$status" = installed ] || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || die "not root and no sudo: install as root: apt-get install ${missing[*]}"
    SUDO=sudo
  fi
  say "apt: installing ${#missing[@]} missing packages: ${missing[*]}"
  $SUDO apt-get update -q
  unavailable=()
  for pkg in "${missing[@]}"; do
    apt-cache show "$pkg" >/dev/null 2>&1 || unavailable+=("$pkg")
  done
  [ ${#unavailable[@]} -eq 0 ] ||
    die "these Debian packages cannot be found by apt: ${unavailable[*]} (Debian 12 ships them in 'main'; is this Debian 12?)"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
else
  say "apt: all ${#APT_PACKAGES[@]} packages present"
fi
for tool in roscore rostest catkin_make; do
  command -v "$tool" >/dev/null || die "'$tool' is missing after the apt step (Debian's ROS 1 packages incomplete)."
done

# --- 2. Python virtual environment (shared by the checkouts of the same requirements) ---------
# Made and filled under a lock, and marked complete last: a checkout set up meanwhile waits for
# it rather than using a half-installed venv. FORCE=1 makes it again.
[ -z "${FORCE:-}" ] || rm -f "$VENV_SHARED/.complete"
if [ ! -f "$VENV_SHARED/.complete" ]; then
  mkdir -p "$(dirname "$VENV_SHARED")"
  (
    flock 9
    if [ ! -f "$VENV_SHARED/.complete" ]; then
      rm -rf "$VENV_SHARED"
      say "venv: creating $VENV_SHARED (system site packages, for Debian's rospy and tf2)"
      "$SYSTEM_PYTHON" -m venv --system-site-packages "$VENV_SHARED"
      say "pip: installing requirements.txt"
      "$VENV_SHARED/bin/python" -m pip install -q --disable-pip-version-check -r "$ROOT/requirements.txt"
      touch "$VENV_SHARED/.complete"
    fi
  ) 9>"$VENV_SHARED.lock"
else
  say "venv: $VENV_SHARED has requirements.txt's packages"
fi
if [ "$(readlink "$VENV" 2>/dev/null)" != "$VENV_SHARED" ]; then
  [ -L "$VENV" ] || rm -rf "$VENV"  # a venv of an earlier set-up, made in the checkout
  ln -sfn "$VENV_SHARED" "$VENV"
fi

# --- 3. catkin workspace (out of the source tree's way) -----------------------------------------
mkdir -p "$WS/src"
[ -L "$WS/src/tiago_routine" ] || ln -sfn "$ROOT" "$WS/src/tiago_routine"
BUILD_INPUTS=("$ROOT/CMakeLists.txt" "$ROOT/package.xml" "$ROOT/setup.py"
  "$ROOT"/msg/*.msg "$ROOT"/srv/*.srv "$ROOT"/action/*.action "$ROOT"/scripts/* "$ROOT"/test/*.test)
if [ -f "$WS/devel/setup.bash" ] && step_is_current catkin "${BUILD_INPUTS[@]}"; then
  say "catkin: workspace up to date"
else
  say "catkin: building the workspace (messages via genpy)"
  # /usr/bin first: catkin's tools need Debian's python3 (a pyenv python3 lacks catkin_pkg).
  (cd "$WS" && PATH="/usr/bin:$PATH" catkin_make -DPYTHON_EXECUTABLE="$VENV/bin/python" \
    -DCMAKE_BUILD_TYPE=Release >"$WS/catkin_make.log" 2>&1) ||
    { tail -n 40 "$WS/catkin_make.log" >&2; die "catkin_make failed (full log: $WS/catkin_make.log)"; }
  mark_done catkin "${BUILD_INPUTS[@]}"
fi
say "done. Use it with: source tools/env.sh"
