"""The whole routine, started as ``make run`` starts it, listens on loopback only.

Every process of the stack is found by walking the process tree down from the launch (roslaunch
starts each node in its own session, so a process-group filter would miss them); each one's
listening sockets are read from its own network namespace's tables (``/proc/PID/net``) and
matched to it by socket inode. A listener bound beyond loopback is exposed when its namespace
has an interface other than ``lo``: in the private namespace of tools/private_net.sh it reaches
nobody. ``TR_NETWORK=host make test`` shows the test failing (rosout's XML-RPC on 0.0.0.0).
"""

from __future__ import annotations

import ipaddress
import os
import signal
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
STARTUP_TIMEOUT_S = 180.0  # wall s until Node A's first status line
MIN_LISTENERS = 10  # the master, rosout and the nodes' XML-RPC servers: a live stack has more
LISTEN = "0A"  # TCP_LISTEN in /proc/net/tcp
UNCONNECTED_UDP = "07"


@dataclass(frozen=True)
class Listener:
    pid: int
    command: str
    address: str
    port: int
    protocol: str
    interfaces: frozenset[str]  # of the listener's network namespace

    @property
    def exposed(self) -> bool:
        """Bound beyond loopback in a namespace that has more than loopback."""
        if ipaddress.ip_address(self.address).is_loopback:
            return False
        return bool(self.interfaces - {"lo"})


def _hex_address(text: str) -> tuple[str, int]:
    """An address of /proc/net/{tcp,udp}{,6}: host-order hex words, then the port."""
    host, port = text.split(":")
    raw = bytes.fromhex(host)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(words)), int(port, 16)


def _children(pid: int) -> list[int]:
    """Every process below ``pid`` (from each process's parent, as ps does)."""
    parents: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").glob("*"):
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    return inodes


def interfaces(pid: int) -> frozenset[str]:
    """The network interfaces of ``pid``'s namespace."""
    rows = Path(f"/proc/{pid}/net/dev").read_text().splitlines()[2:]
    return frozenset(row.split(":")[0].strip() for row in rows)


def listeners(pid: int) -> list[Listener]:
    """The TCP listeners and unconnected UDP sockets ``pid`` holds, from its namespace."""
    try:
        inodes = _socket_inodes(pid)
        command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:120]
        network = interfaces(pid)
    except OSError:  # it ended
        return []
    found = []
    for protocol in ("tcp", "tcp6", "udp", "udp6"):
        try:
            rows = Path(f"/proc/{pid}/net/{protocol}").read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            state, inode = fields[3], fields[9]
            if inode in inodes and state in (LISTEN, UNCONNECTED_UDP):
                address, port = _hex_address(fields[1])
                found.append(Listener(pid, command, address, port, protocol, network))
    return found


def _wait_for_node_a(launch: subprocess.Popen, log: Path) -> None:
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    while time.monotonic() < deadline:
        output = log.read_text(errors="replace")
        if "[routine" in output:
            return
        if launch.poll() is not None:
            pytest.fail(f"make run's stack ended before Node A started:\n{output[-3000:]}")
        time.sleep(0.5)
    pytest.fail(f"no status line of Node A within {STARTUP_TIMEOUT_S:.0f} s:\n{output[-3000:]}")


@pytest.mark.ros
def test_the_routine_stack_listens_on_loopback_only(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "TR_PRIVATE_NET"}  # a fresh start
    env.update(RESULTS=str(tmp_path), PYTHONUNBUFFERED="1")
    log = tmp_path / "run.log"
    with log.open("w") as output:
        launch = subprocess.Popen(
            [str(ROOT / "tools/private_net.sh"), str(ROOT / "tools/run.sh")],
            cwd=ROOT,
            env=env,
            stdout=output,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        _wait_for_node_a(launch, log)
        found = [s for pid in _children(launch.pid) for s in listeners(pid)]
    finally:
        os.killpg(launch.pid, signal.SIGTERM)
        try:
            launch.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)
    assert len(found) >= MIN_LISTENERS, f"too few listeners to be the whole stack: {found}"
    bad = [s for s in found if s.exposed]
    assert not bad, "listening beyond loopback:\n" + "\n".join(
        f"{s.protocol} {s.address}:{s.port} pid {s.pid} {s.command}" for s in bad
    )


def test_addresses_of_proc_net_are_read_in_network_order() -> None:
    assert _hex_address("0100007F:2C8B") == ("127.0.0.1", 11403)
    assert _hex_address("00000000:0016") == ("0.0.0.0", 22)
    assert _hex_address("00000000000000000000000001000000:1F90") == ("::1", 8080)
