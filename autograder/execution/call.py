"""One execute_request in flight: its output as it arrives (capped), its reply, its deadline.

Examples
--------
>>> Exec("ok").status, Exec("timeout").lost_reply
('ok', False)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from . import messages
from .capture import CappedText
from .channels import Channels, KernelDied
from .outcomes import Limits

_IDLE_GRACE = 1.0  # after the reply, how long to wait for the last outputs on iopub


@dataclass
class Exec:
    """The raw outcome of one execute_request."""

    status: str  # ok | error | timeout | died
    output: str = ""
    reply: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    lost_reply: bool = False  # the reply was over the frame cap and was dropped


class Call:
    """One execute_request: its output so far, its reply, whether iopub went idle.

    :meth:`wait` may be called again after a timeout (e.g. once the kernel was interrupted):
    it goes on collecting the same request's messages.
    """

    def __init__(self, channels: Channels, code: str, limits: Limits,
                 user_expressions: dict | None = None) -> None:
        self.channels, self.limits = channels, limits
        self.start = time.monotonic()
        self.msg_id = channels.send(
            "execute_request",
            {
                "code": code,
                "silent": False,
                "store_history": user_expressions is None,
                "user_expressions": user_expressions or {},
                "allow_stdin": False,
                "stop_on_error": False,
            },
        )
        self.out = CappedText(limits.output_bytes)
        self.reply: dict[str, Any] | None = None
        self.idle = self.lost_reply = self.lost_output = False
        self.idle_by = 0.0  # once the reply is in: how long to wait for iopub's idle

    def text(self) -> str:
        out = self.out.text()
        if not self.lost_output:
            return out
        return out + ("\n" if out else "") + messages.dropped_output(
            Channels.frame_limit(self.limits))

    def _elapsed(self) -> float:
        return time.monotonic() - self.start

    def wait(self, deadline: float) -> Exec:
        while self.reply is None or not self.idle:
            wait_until = min(deadline, self.idle_by) if self.reply is not None else deadline
            try:
                got = self.channels.recv(wait_until)
            except KernelDied:  # a dying kernel breaks its channels too: no note about dropping
                return Exec("died", self.out.text(), seconds=self._elapsed())
            if got is None:
                if self.reply is not None:  # iopub lost its idle (an oversized frame?)
                    break
                return Exec("timeout", self.text(), seconds=self._elapsed())
            self._take(*got)
        assert self.reply is not None
        status = "ok" if self.reply.get("status") == "ok" else "error"
        return Exec(status, self.text(), self.reply, self._elapsed(), self.lost_reply)

    def _take(self, channel: str, msg: dict[str, Any]) -> None:
        """One message from the kernel: ours, it goes to the output or is the reply."""
        if channel == "dropped":
            if msg["channel"] == "iopub":
                self.lost_output = True
            elif self.reply is None:  # our reply was the oversized frame (a huge traceback?)
                self.lost_reply, self.reply = True, {}
                self.idle_by = time.monotonic() + _IDLE_GRACE
            return
        if msg.get("parent_header", {}).get("msg_id") != self.msg_id:
            return
        content = msg.get("content")
        if not isinstance(content, dict):
            return
        kind = msg.get("header", {}).get("msg_type")
        if channel == "shell":
            if kind == "execute_reply":
                self.reply = content
                self.idle_by = time.monotonic() + _IDLE_GRACE
        elif kind == "stream":
            self.out.add(content.get("text"))
        elif kind in ("execute_result", "display_data", "update_display_data"):
            data = content.get("data")
            if isinstance(data, dict) and isinstance(data.get("text/plain"), str):
                self.out.add(data["text/plain"] + "\n")
        elif kind == "status" and content.get("execution_state") == "idle":
            self.idle = True
