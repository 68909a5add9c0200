#!/usr/bin/env bash
# tools/private_net.sh CMD [ARG...]: run CMD with tools/env.sh sourced, in a private network
# namespace whose only interface is loopback. `make run`, `make test` and `make bench` run
# through it. `tools/private_net.sh bash` gives a shell there (it prints its namespace's PID);
# `tools/private_net.sh --join PID CMD...` runs CMD in the namespace of process PID (a second
# terminal beside the first: rostopic, rosservice).
#
# Why a namespace: a ROS 1 node's XML-RPC and TCPROS servers are its public API (`shutdown`
# among the slave methods), and roscpp binds them to every interface whatever ROS_HOSTNAME or
# ROS_IP say (Debian's rosout listens on 0.0.0.0). Inside a network namespace with only `lo`,
# a bind to 0.0.0.0 reaches nobody, whichever language the node is written in. A side effect:
# stacks in separate namespaces cannot collide on ports.
#
# TR_NETWORK selects the network:
#   auto     (default) the private namespace; where the kernel refuses one (no root and no
#            unprivileged user namespaces), a warning and the host's network
#   private  the private namespace or an error
#   host     the host's network, for a stack that spans machines (ROS_MASTER_URI elsewhere).
#            Every node then listens on the host's interfaces: anyone who can reach them can
#            call its slave API. Use it on a trusted network only (docs/networking.md).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mode=${TR_NETWORK:-auto}
say() { printf '[private_net] %s\n' "$*" >&2; }
netns() { readlink /proc/self/ns/net; }

case $mode in
  auto | private | host) ;;
  *) say "error: TR_NETWORK=$mode: use auto, private or host"; exit 2 ;;
esac
[ $# -gt 0 ] || { say "usage: tools/private_net.sh [--join PID] CMD [ARG...]"; exit 2; }

if [ "$1" = --join ]; then
  [ $# -ge 3 ] || { say "usage: tools/private_net.sh --join PID CMD [ARG...]"; exit 2; }
  pid=$2
  shift 2
  [ -e "/proc/$pid/ns/net" ] || { say "error: no process $pid"; exit 1; }
  join=(--net)  # a namespace made without root belongs to a user namespace: join both
  [ "$(readlink "/proc/$pid/ns/user")" = "$(readlink /proc/self/ns/user)" ] ||
    join=(--user --net --preserve-credentials)
  TR_PRIVATE_NET=$(readlink "/proc/$pid/ns/net") exec nsenter --target "$pid" "${join[@]}" \
    "$0" "$@"
fi

if [ "$mode" = host ]; then
  say "TR_NETWORK=host: the ROS nodes listen on this machine's network interfaces"
elif [ "${TR_PRIVATE_NET:-}" = "$(netns)" ]; then
  :  # already inside the namespace this script made (a nested call)
elif [ -n "${TR_PRIVATE_NET_ENTERING:-}" ]; then
  unset TR_PRIVATE_NET_ENTERING  # just entered by the exec below
  command -v ip >/dev/null || { say "error: 'ip' (iproute2) is missing: run 'make setup'"; exit 1; }
  ip link set lo up
  TR_PRIVATE_NET=$(netns)
  export TR_PRIVATE_NET
  say "a private network (loopback only) for PID $$; join it: tools/private_net.sh --join $$ CMD"
else
  # Root may make a network namespace directly; anyone else needs a user namespace too
  # (unprivileged user namespaces, on by default in Debian 12's kernel).
  for flags in "--net" "--user --map-root-user --net"; do
    # shellcheck disable=SC2086
    if unshare $flags true 2>/dev/null; then
      # shellcheck disable=SC2086
      TR_PRIVATE_NET_ENTERING=1 exec unshare $flags "$0" "$@"
    fi
  done
  reason="the kernel refused a network namespace (unshare --net; unshare --user --net)"
  if [ "$mode" = private ]; then
    say "error: $reason; set TR_NETWORK=host to run on the host's network"
    exit 1
  fi
  say "warning: $reason: running on the host's network, where the ROS nodes listen on every"
  say "interface (allow user namespaces: sysctl kernel.unprivileged_userns_clone=1)"
fi

set +eu  # ROS's setup scripts are not written for -eu
# shellcheck source=tools/env.sh disable=SC1091
source "$here/env.sh" || exit 1
exec "$@"
