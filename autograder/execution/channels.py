"""The two ZMQ channels the grader drives a kernel with: shell (requests) and iopub (output).

The transport is ``ipc`` (unix sockets in one private directory, since the sandbox has no
network at all), and the grader's sockets refuse oversized frames and queue only a few
messages, so a hostile kernel cannot make the grader hold more than a bounded amount of its
output in memory.

libzmq answers an oversized frame by closing that connection for good (a protocol error is
never reconnected; measured): every later output or reply would be lost. So each socket has a
monitor, and a channel that disconnects while the kernel lives is replaced by a fresh socket;
:meth:`Channels.recv` then reports ``("dropped", {"channel": ...})`` so the caller can say that
a message was dropped.

Examples
--------
>>> Channels.frame_limit(Limits(output_bytes=200_000, export_bytes=1_000_000))
4000000
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import zmq
from jupyter_client.session import Session
from zmq.utils.monitor import recv_monitor_message

from .outcomes import Limits

_POLL_MS = 50  # how often a waiting grader looks at whether the kernel process still lives
_SEND_TIMEOUT_MS = 1000


class KernelDied(Exception):
    """The kernel process ended while the grader was waiting for it."""


class Channels:
    """The grader's shell and iopub sockets to one kernel, signed with its session's key.

    Parameters
    ----------
    info
        The kernel's connection info (``ip`` is the sockets' path prefix, ``*_port`` numbers).
    session
        The session whose key signs and checks every message.
    limits
        Sets the largest frame accepted (:meth:`frame_limit`).
    alive
        Whether the kernel process still lives: :meth:`recv` raises KernelDied when it does
        not and nothing is left to read.
    """

    def __init__(self, info: dict[str, Any], session: Session, limits: Limits,
                 alive: Callable[[], bool]) -> None:
        self.session, self.limits, self.alive = session, limits, alive
        self.ctx: zmq.Context[Any] | None = zmq.Context()
        # Defaults for every socket of this context: drop a peer sending an oversized frame,
        # queue few messages, reconnect fast (the kernel binds a few hundred ms after us).
        self.ctx.setsockopt(zmq.MAXMSGSIZE, self.frame_limit(limits))
        self.ctx.setsockopt(zmq.RCVHWM, 64)
        self.ctx.setsockopt(zmq.LINGER, 0)
        self.ctx.setsockopt(zmq.RECONNECT_IVL, 20)
        # A DEALER whose connection libzmq has terminated blocks in send() forever (measured):
        # no send may wait longer than this.
        self.ctx.setsockopt(zmq.SNDTIMEO, _SEND_TIMEOUT_MS)
        base = f"ipc://{info['ip']}-"
        self._urls = {
            "shell": base + str(info["shell_port"]),
            "iopub": base + str(info["iopub_port"]),
        }
        self.poller = zmq.Poller()
        self._monitors: dict[Any, str] = {}
        self.shell = self._socket("shell")
        self.iopub = self._socket("iopub")
        self.dropped = {"shell": 0, "iopub": 0}

    def _socket(self, channel: str) -> Any:
        """A connected socket for ``channel``, with a monitor watching for disconnections."""
        assert self.ctx is not None
        sock = self.ctx.socket(zmq.DEALER if channel == "shell" else zmq.SUB)
        if channel == "iopub":
            sock.setsockopt(zmq.SUBSCRIBE, b"")
        monitor = sock.get_monitor_socket(zmq.EVENT_DISCONNECTED)
        sock.connect(self._urls[channel])
        self.poller.register(sock, zmq.POLLIN)
        self.poller.register(monitor, zmq.POLLIN)
        self._monitors[monitor] = channel
        return sock

    def _replace(self, channel: str, monitor: Any) -> None:
        """Close a channel libzmq has given up on (oversized frame) and connect a new one."""
        old = self.shell if channel == "shell" else self.iopub
        for sock in (old, monitor):
            self.poller.unregister(sock)
        self._monitors.pop(monitor, None)
        old.disable_monitor()
        monitor.close(linger=0)
        old.close(linger=0)
        new = self._socket(channel)
        if channel == "shell":
            self.shell = new
        else:
            self.iopub = new
        self.dropped[channel] += 1

    @staticmethod
    def frame_limit(limits: Limits) -> int:
        """Largest ZMQ frame the grader accepts: room for capped output and an export."""
        return max(1_000_000, 4 * limits.export_bytes, 4 * limits.output_bytes)

    def close(self) -> None:
        """Close every socket at once (nothing queued is worth waiting for)."""
        if self.ctx is not None:
            self.ctx.destroy(linger=0)
            self.ctx = None

    def send(self, msg_type: str, content: dict[str, Any]) -> str:
        """Send a request on shell and return its msg_id; never blocks for long.

        If the shell connection is stuck, it is replaced and the request sent once more; if
        that fails too, the request is lost and the caller's deadline ends the wait.
        """
        msg = self.session.msg(msg_type, content)
        for attempt in range(2):
            try:
                self.session.send(self.shell, msg)
                break
            except zmq.Again:
                if attempt == 0:
                    monitor = next(m for m, c in self._monitors.items() if c == "shell")
                    self._replace("shell", monitor)
        return msg["header"]["msg_id"]

    def recv(self, deadline: float) -> tuple[str, dict[str, Any]] | None:
        """The next message from shell or iopub before ``deadline``, as (channel, message).

        Returns None at the deadline; raises KernelDied when the kernel process has ended.
        Messages that fail the HMAC check or do not parse are dropped. A channel whose
        connection broke (an oversized frame, or the kernel dying) is reconnected and reported
        as ``("dropped", {"channel": name})``.
        """
        while True:
            now = time.monotonic()
            if now >= deadline:
                return None
            timeout = min(_POLL_MS, max(1, int((deadline - now) * 1000)))
            ready = dict(self.poller.poll(timeout))
            for monitor, channel in list(self._monitors.items()):
                if monitor in ready:
                    event = recv_monitor_message(monitor)
                    if event.get("event") == zmq.EVENT_DISCONNECTED:
                        self._replace(channel, monitor)
                        return "dropped", {"channel": channel}
            for sock, name in ((self.shell, "shell"), (self.iopub, "iopub")):
                if sock in ready:
                    frames = sock.recv_multipart(copy=True)
                    try:
                        _, parts = self.session.feed_identities(frames, copy=True)
                        return name, self.session.deserialize(parts, content=True, copy=True)
                    except Exception:  # forged, truncated or garbled: not from our kernel
                        continue
            if not ready and not self.alive():
                raise KernelDied()

    def wait_ready(self, deadline: float) -> bool:
        """Until the kernel answers on shell and its iopub reaches us (its welcome or a
        status); False at ``deadline``. Raises KernelDied if the kernel ends first."""
        shell_ok = iopub_ok = False
        next_ask = 0.0
        while not (shell_ok and iopub_ok):
            now = time.monotonic()
            if now >= next_ask:
                self.send("kernel_info_request", {})
                next_ask = now + 0.25
            got = self.recv(min(deadline, next_ask))
            if got is None:
                if time.monotonic() >= deadline:
                    return False
                continue
            channel, msg = got
            if channel == "dropped":
                continue
            if channel == "shell" and msg["header"].get("msg_type") == "kernel_info_reply":
                shell_ok = True
            elif channel == "iopub":
                iopub_ok = True
        return True
