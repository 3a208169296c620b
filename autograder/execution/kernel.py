"""One kernel: its private files, its process (:mod:`.processes`) and its channels
(:mod:`.channels`), started together and removed together.

We launch ``ipykernel`` ourselves (no KernelManager): the command line comes from
:mod:`.sandbox`, and the sockets live in one private directory that the kernel's uid may write
only until it has bound them (:meth:`Kernel.lock_files`).

Examples
--------
>>> Kernel.frame_limit(Limits(output_bytes=200_000, export_bytes=1_000_000))
4000000
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import sys
import tempfile
from typing import Any

from jupyter_client.session import Session

from .channels import Channels, KernelDied
from .outcomes import Limits
from .processes import KernelProcess
from .sandbox import allocate_uid, kernel_argv, kernel_env, release_uid

__all__ = ["Kernel", "KernelDied"]

_PORTS = {"shell_port": 1, "iopub_port": 2, "stdin_port": 3, "control_port": 4, "hb_port": 5}


class Kernel:
    """A fresh kernel in (or, if ``sandbox`` is false, outside) the sandbox.

    Use as a context manager: leaving it kills every process the kernel started and removes
    its files. :attr:`channels` talks to it, :attr:`process` controls it; both exist once
    :meth:`start` has run.
    """

    #: The interpreter that runs ipykernel (tests point it at a broken one).
    python: str = sys.executable
    frame_limit = staticmethod(Channels.frame_limit)

    def __init__(self, limits: Limits, *, sandbox: bool) -> None:
        self.limits = limits
        self.sandbox = sandbox
        self.uid: int | None = None
        self.process: KernelProcess | None = None
        self.channels: Channels | None = None
        self._dir = tempfile.mkdtemp(prefix="agx-")  # 0700: other host users see nothing
        if len(self._dir) > 80:  # a unix socket path has at most 107 bytes
            os.rmdir(self._dir)
            self._dir = tempfile.mkdtemp(prefix="agx-", dir="/tmp")
        self.ipc_dir = os.path.join(self._dir, "k")
        self.home = os.path.join(self._dir, "home")  # unsandboxed only; inside it is /tmp/work
        self.log_path = os.path.join(self._dir, "kernel.log")
        self.session = Session(key=secrets.token_hex(32).encode(), username="grader")

    def start(self) -> None:
        """Launch the kernel process and connect its channels (no waiting)."""
        os.mkdir(self.ipc_dir)
        os.chmod(self.ipc_dir, 0o777)  # the kernel's uid binds its sockets here; locked later
        conn = os.path.join(self.ipc_dir, "kernel.json")
        info = dict(
            _PORTS,
            ip=os.path.join(self.ipc_dir, "s"),
            transport="ipc",
            key=self.session.key.decode(),
            signature_scheme="hmac-sha256",
            kernel_name="",
        )
        with open(conn, "w") as f:
            json.dump(info, f)
        os.chmod(conn, 0o644)
        cmd = [
            self.python,
            "-m",
            "ipykernel_launcher",
            "-f",
            conn,
            "--HistoryManager.enabled=False",
            "--IPKernelApp.capture_fd_output=True",
        ]
        if self.sandbox:
            self.uid = allocate_uid()
            cwd = None
            env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin")}
        else:
            cwd = os.path.join(self._dir, "work")
            os.makedirs(cwd)
            os.makedirs(self.home)
            env = kernel_env(self.home)
            env["JPY_PARENT_PID"] = str(os.getpid())  # ipykernel exits if the grader dies
        argv = kernel_argv(
            cmd, self.limits, sandbox=self.sandbox, uid=self.uid, ipc_dir=self.ipc_dir
        )
        self.channels = Channels(info, self.session, self.limits, self.alive)
        self.process = KernelProcess(argv, self.log_path, uid=self.uid, cwd=cwd, env=env)

    def wait_ready(self, deadline: float) -> bool:
        """Until the kernel answers on both channels; then its uid may no longer write in the
        socket directory (else student code could fill the grader's disk one capped file at a
        time). False at ``deadline``; raises KernelDied if it ends first."""
        assert self.channels is not None
        if not self.channels.wait_ready(deadline):
            return False
        self.lock_files()
        return True

    def lock_files(self) -> None:
        """The socket directory becomes read-only for the kernel's uid."""
        os.chmod(self.ipc_dir, 0o555)

    def alive(self) -> bool:
        return self.process is not None and self.process.alive()

    @property
    def proc(self) -> Any:
        """The ``subprocess.Popen`` of the kernel (bwrap in the sandbox), None before start."""
        return self.process.proc if self.process is not None else None

    def log_tail(self, size: int = 600) -> str:
        return self.process.log_tail(size) if self.process is not None else ""

    def kill(self) -> None:
        """Kill the kernel and everything it started; idempotent."""
        if self.process is not None:
            self.process.kill()

    def close(self) -> None:
        self.kill()
        if self.channels is not None:
            self.channels.close()
        if self.uid is not None:
            release_uid(self.uid)
            self.uid = None
        try:
            os.chmod(self.ipc_dir, 0o700)
        except OSError:
            pass
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> Kernel:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
