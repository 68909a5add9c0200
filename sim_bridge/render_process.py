"""The head camera rendered in a child process, so physics never waits for it.

MuJoCo's Python calls hold the GIL: a 60 ms software-rendered frame in a thread would stall
the physics loop for 60 ms. Here a spawned process owns the EGL context and renders from a copy
of ``qpos`` placed in shared memory; the bridge hands over a state when the renderer is idle
and collects the pixels when they are ready, never blocking. Requests and answers go through a
pipe, not through locks shared with the child: a child that dies holding a lock (a crash, a
kill) would leave the bridge blocked on it, where a pipe just reads as closed. Each request
names the images it wants (a driver renders only the streams someone subscribes to, as
openni2_camera does): a software-rendered RGB frame costs ~2.5 depth frames of CPU that the
other nodes need, and a frame that wants both takes them from one pass. The decimated depth
stream is rendered at its own low resolution (as image_proc's crop_decimate would publish it,
but a tenth of the full frame's cost), for the costmap, which needs no more.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import struct
import sys
import tempfile
import time
from collections.abc import Iterable
from multiprocessing import shared_memory

import mujoco
import numpy as np

from sim_bridge.sensors import CameraRenderer, camera_matrix
from sim_bridge.tiago import CAMERA_HEIGHT, CAMERA_NAME, CAMERA_WIDTH

START_TIMEOUT_S = 60.0
RENDER, STOP = b"r", b"s"  # the parent's requests on the pipe
STREAMS = ("rgb", "depth", "depth_decimated")
HEADER = 1 + len(STREAMS)  # the state's leading slots: sim time, then a flag a stream


def _worker(
    model_path: str,
    names: dict,
    nq: int,
    width: int,
    height: int,
    decimation: int,
    connection,
) -> None:
    # Ctrl-C reaches the whole process group: the parent stops this child (or, should the
    # parent die, the loop notices that its parent changed).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    os.environ.setdefault("MUJOCO_GL", "egl")
    model = mujoco.MjModel.from_binary_path(model_path)
    data = mujoco.MjData(model)
    memory = {key: shared_memory.SharedMemory(name=name) for key, name in names.items()}
    state = np.ndarray((nq + HEADER,), np.float64, memory["state"].buf)
    images = _images(memory, width, height, decimation)
    full = CameraRenderer(model, width, height)
    decimated = CameraRenderer(model, width // decimation, height // decimation)
    render = {
        "rgb": full.rgb,
        "depth": full.depth,
        "depth_decimated": decimated.depth,
    }
    try:
        from OpenGL import GL

        text = GL.glGetString(GL.GL_RENDERER).decode()
    except Exception as error:
        text = f"unknown ({error})"
    connection.send(text)  # ready
    while os.getppid() == parent:
        if not connection.poll(0.5):
            continue
        try:
            if connection.recv_bytes() == STOP:
                break
        except EOFError:  # the parent is gone
            break
        start = time.perf_counter()
        data.qpos[:] = state[HEADER:]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)  # camera poses are not part of kinematics
        wanted = {key for key, flag in zip(STREAMS, state[1:HEADER], strict=True) if flag}
        if {"rgb", "depth"} <= wanted:  # one pass holds both
            images["rgb"][:], images["depth"][:] = full.rgb_and_depth(data)
            wanted -= {"rgb", "depth"}
        for key in wanted:
            images[key][:] = render[key](data)
        connection.send_bytes(struct.pack("d", time.perf_counter() - start))  # done
    full.close()
    decimated.close()
    for block in memory.values():
        block.close()


def _shapes(width: int, height: int, decimation: int) -> dict[str, tuple[tuple, type]]:
    low = (height // decimation, width // decimation)
    return {
        "rgb": ((height, width, 3), np.uint8),
        "depth": ((height, width), np.float32),
        "depth_decimated": (low, np.float32),
    }


def _images(memory: dict, width: int, height: int, decimation: int) -> dict[str, np.ndarray]:
    """The streams' images as arrays over their shared memory blocks."""
    return {
        key: np.ndarray(shape, dtype, memory[key].buf)
        for key, (shape, dtype) in _shapes(width, height, decimation).items()
    }


class RenderProcess:
    """Parent-side handle: ``submit`` a state, ``collect`` the frame when it is ready.

    ``decimation``: the decimated depth stream's width and height are the full frame's
    divided by it."""

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = CAMERA_WIDTH,
        height: int = CAMERA_HEIGHT,
        decimation: int = 4,
    ) -> None:
        self.width, self.height, self.decimation = width, height, decimation
        fovy = float(model.cam(CAMERA_NAME).fovy[0])
        self.intrinsics = camera_matrix(width, height, fovy)
        self.decimated_size = (width // decimation, height // decimation)
        self.decimated_intrinsics = camera_matrix(*self.decimated_size, fovy)
        handle, self._model_path = tempfile.mkstemp(suffix=".mjb", prefix="tiago_world_")
        os.close(handle)
        mujoco.mj_saveModel(model, self._model_path, None)
        sizes = {
            key: int(np.prod(shape)) * np.dtype(dtype).itemsize
            for key, (shape, dtype) in _shapes(width, height, decimation).items()
        }
        sizes["state"] = (model.nq + HEADER) * 8
        self._memory = {
            key: shared_memory.SharedMemory(create=True, size=size) for key, size in sizes.items()
        }
        self._state = np.ndarray((model.nq + HEADER,), np.float64, self._memory["state"].buf)
        self._images = _images(self._memory, width, height, decimation)
        context = mp.get_context("spawn")
        self._connection, child_end = context.Pipe()
        self._gl_renderer = ""
        self._render_seconds = 0.0
        self._busy = False
        self._closed = False
        self._stamp = 0.0
        self._wanted: tuple[str, ...] = ()
        self.frames = 0
        self._process = context.Process(
            target=_worker,
            name="sim_bridge_camera",
            daemon=True,
            args=(
                self._model_path,
                {k: m.name for k, m in self._memory.items()},
                model.nq,
                width,
                height,
                decimation,
                child_end,
            ),
        )
        # A spawned child re-runs the parent's main script unless that has no __file__; the
        # worker lives in this module, so the child needs none of the bridge's start-up.
        main = sys.modules["__main__"]
        main_file = main.__dict__.pop("__file__", None)
        try:
            self._process.start()
        finally:
            if main_file is not None:
                main.__file__ = main_file
        child_end.close()  # the child holds its end: the parent's reads EOF once it is gone

    def wait_ready(self, timeout: float = START_TIMEOUT_S) -> bool:
        """True once the child renders; False if it died or did not start in time."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                if self._connection.poll(0.1):
                    self._gl_renderer = self._connection.recv()
                    return True
            except (EOFError, OSError):
                return False
            if not self._process.is_alive():
                return False
        return False

    @property
    def pid(self) -> int | None:
        """The child's process id."""
        return self._process.pid

    @property
    def exitcode(self) -> int | None:
        """The child's exit code once it ended (negative: the signal that ended it), else None."""
        return self._process.exitcode

    @property
    def gl_renderer(self) -> str:
        return self._gl_renderer or "starting"

    @property
    def render_seconds(self) -> float:
        return self._render_seconds

    def submit(self, data: mujoco.MjData, streams: Iterable[str] = STREAMS) -> bool:
        """Hand over the current state, to render the ``streams`` asked for, if the renderer
        is idle; never blocks."""
        wanted = tuple(streams)
        if unknown := set(wanted) - set(STREAMS):
            raise ValueError(f"unknown camera streams {sorted(unknown)}; known: {STREAMS}")
        if self._busy or not self._process.is_alive():
            return False
        self._state[:HEADER] = (data.time, *(key in wanted for key in STREAMS))
        self._state[HEADER:] = data.qpos
        self._stamp, self._wanted = float(data.time), wanted
        try:
            self._connection.send_bytes(RENDER)
        except OSError:  # the child is gone
            return False
        self._busy = True
        return True

    def wait_done(self, timeout: float) -> bool:
        """Block until the submitted frame is rendered (True), or ``timeout`` wall s passed."""
        return not self._busy or self._connection.poll(timeout)

    def collect(self) -> tuple[float, dict[str, np.ndarray]] | None:
        """(sim time of the state, the images asked for by stream) once a submitted frame is
        done, else None."""
        if not self._busy or not self._connection.poll(0):
            return None
        self._busy = False
        try:
            (self._render_seconds,) = struct.unpack("d", self._connection.recv_bytes())
        except (EOFError, OSError):  # died while rendering: no frame
            return None
        self.frames += 1
        return self._stamp, {key: self._images[key].copy() for key in self._wanted}

    def close(self) -> None:
        """Stop the child and free the shared memory (safe to call twice)."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(OSError):  # already gone
            self._connection.send_bytes(STOP)
        self._process.join(timeout=5.0)
        if self._process.is_alive():
            self._process.terminate()
        self._connection.close()
        for block in self._memory.values():
            block.close()
            block.unlink()
        os.unlink(self._model_path)


def start_renderer(
    model: mujoco.MjModel, decimation: int, attempts: int
) -> tuple[RenderProcess | None, list[str]]:
    """A render process that renders, started up to ``attempts`` times (one died on its way up
    once in many runs: a crash in the GL stack), and why each start that failed failed."""
    failures = []
    for _ in range(attempts):
        process = RenderProcess(model, decimation=decimation)
        if process.wait_ready():
            return process, failures
        failures.append(
            "timed out" if process.exitcode is None else f"exit code {process.exitcode}"
        )
        process.close()
    return None, failures
