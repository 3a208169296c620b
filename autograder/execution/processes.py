"""Process control of one kernel: launch it, watch it, interrupt it, and kill all it started.

Sandboxed, the process we start is bwrap, and every process of the run carries the run's own
uid (see :func:`.sandbox.allocate_uid`): :func:`uid_processes` is the one place that finds
them. Unsandboxed, the kernel's children are found from its process tree instead.

Examples
--------
>>> uid_processes(399_999_999)  # a uid no process carries
[]
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Iterable
from typing import Any


def uid_processes(uid: int, attrs: Iterable[str] = ()) -> list[Any]:
    """The live processes (``psutil.Process``, zombies left out) whose real or effective uid
    is ``uid``; ``attrs`` are fetched in the same scan (``p.info``).

    A zombie holds nothing but its pid, and whoever adopted it reaps it: it is never ours to
    kill or to wait for.
    """
    import psutil

    found = []
    for p in psutil.process_iter(["uids", "status", *attrs]):
        uids = p.info["uids"]
        if uids and uid in (uids.real, uids.effective) \
                and p.info["status"] != psutil.STATUS_ZOMBIE:
            found.append(p)
    return found


def _kill(procs: Iterable[Any]) -> None:
    import psutil

    for p in procs:
        try:
            p.kill()
        except psutil.Error:
            pass


class KernelProcess:
    """The kernel's process (bwrap in the sandbox) and everything it starts.

    Parameters
    ----------
    argv
        The whole command line (from :func:`.sandbox.kernel_argv`).
    log_path
        Where its stdout and stderr go (read back by :meth:`log_tail`).
    uid
        The run's own uid when sandboxed, else None.
    cwd, env
        The working directory (None: bwrap sets it inside) and the whole environment.
    """

    def __init__(self, argv: list[str], log_path: str, *, uid: int | None,
                 cwd: str | None, env: dict[str, str]) -> None:
        self.uid = uid
        self.log_path = log_path
        self.descendants: set[int] = set()
        # An interpreter that cannot be executed raises OSError here (unsandboxed) or makes
        # prlimit exit at once with a message in the log (sandboxed); the caller says which.
        with open(log_path, "wb") as log:
            self.proc: subprocess.Popen[bytes] = subprocess.Popen(
                argv,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=log,
                cwd=cwd,
                env=env,
                start_new_session=True,
                close_fds=True,
            )

    @property
    def sandboxed(self) -> bool:
        return self.uid is not None

    def alive(self) -> bool:
        return self.proc.poll() is None

    def exit_signal(self) -> int | None:
        """The signal that ended the kernel, if one did (bwrap reports it as 128 + signal)."""
        rc = self.proc.returncode
        if rc is None:
            return None
        if rc < 0:
            return -rc
        if self.sandboxed and rc > 128:
            return rc - 128
        return None

    def log_tail(self, size: int = 600) -> str:
        try:
            with open(self.log_path, "rb") as f:
                f.seek(max(0, os.path.getsize(self.log_path) - size))
                return f.read().decode("utf-8", "replace").strip()
        except OSError:
            return ""

    def _run_processes(self, attrs: Iterable[str] = ()) -> list[Any]:
        """The processes of this run: by uid in the sandbox, else the kernel's own tree."""
        import psutil

        if self.sandboxed:
            return uid_processes(self.uid, attrs)  # type: ignore[arg-type]
        root = psutil.Process(self.proc.pid)
        return [root, *root.children(recursive=True)]

    def remember_descendants(self) -> None:
        """Unsandboxed runs: note the kernel's children now, to kill them at the end."""
        import psutil

        if self.sandboxed or not self.alive():
            return
        try:
            kids = psutil.Process(self.proc.pid).children(recursive=True)
        except psutil.Error:
            return
        self.descendants.update(k.pid for k in kids)

    def kernel_process(self) -> Any:
        """The ipykernel process itself (a ``psutil.Process``; None if gone or not found).

        Sandboxed, the process we started is bwrap; the kernel is the oldest process of this
        run that runs ``ipykernel_launcher`` (a fork of it is younger).
        """
        import psutil

        if not self.alive():
            return None
        try:
            procs = [p for p in self._run_processes(["cmdline", "create_time"])
                     if "ipykernel_launcher" in " ".join(p.cmdline() or [])]
            return min(procs, key=lambda p: p.create_time()) if procs else None
        except psutil.Error:
            return None

    def interrupt(self) -> int | None:
        """SIGINT to the kernel process (a KeyboardInterrupt in the running cell, as Jupyter's
        interrupt button does); its pid, or None when it could not be found."""
        proc = self.kernel_process()
        if proc is None:
            return None
        try:
            os.kill(proc.pid, signal.SIGINT)
        except OSError:
            return None
        return proc.pid

    def kill_others(self, keep: int, wait: float = 1.0) -> None:
        """Kill every process of this run but the kernel ``keep`` (what an interrupted cell
        started: a fork bomb's children must not outlive its cell). Repeated until none is
        left or ``wait`` seconds have passed (a bomb forks while it is being killed)."""
        import psutil

        deadline = time.monotonic() + wait
        while True:
            try:
                if self.sandboxed:  # the whole uid but the kernel
                    procs = [p for p in uid_processes(self.uid) if p.pid != keep]  # type: ignore[arg-type]
                else:
                    procs = [p for p in psutil.Process(keep).children(recursive=True)
                             if p.status() != psutil.STATUS_ZOMBIE]
            except psutil.Error:
                return
            if not procs or time.monotonic() > deadline:
                return
            _kill(procs)
            time.sleep(0.01)

    def kill(self) -> None:
        """Kill the kernel and everything it started; idempotent."""
        import psutil

        self.remember_descendants()
        if self.proc.poll() is None:
            try:  # the whole session: prlimit/bwrap and, unsandboxed, the kernel's children
                os.killpg(self.proc.pid, signal.SIGKILL)
            except OSError:
                self.proc.kill()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)
        for pid in self.descendants:
            try:
                psutil.Process(pid).kill()
            except psutil.Error:
                pass
        if self.uid is not None:
            reap_uid(self.uid)


def reap_uid(uid: int, wait: float = 3.0) -> None:
    """Wait until no live process carries ``uid``, killing any that does.

    The PID namespace dies with bwrap, but its processes take a few milliseconds to go; this
    also is the safety net that proves it. Every process with a run's own uid is that run's.
    """
    deadline = time.monotonic() + wait
    while True:
        left = uid_processes(uid)
        _kill(left)
        if not left or time.monotonic() > deadline:
            return
        time.sleep(0.01)
