"""The sandbox's mount list and limits, probed from inside: a Python process started with the
kernel's own command line (bwrap, setpriv, prlimit) reports what it can read and write.

Read-only roots (/usr, /etc, the interpreter's prefix), the one writable bind (the socket
directory), the private /tmp and cwd, and the file-size, open-file and tmpfs limits, each
just under and just over its number. The mount table the process sees
(``/proc/self/mountinfo``) is compared with what the sandbox means to bind: every mount point
and its read-only flag (a failed write alone proves nothing: a non-root uid gets EACCES on a
writable /etc too).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import textwrap

import pytest

from autograder.execution import Limits, sandbox
from autograder.execution.sandbox import SANDBOX_CWD, SANDBOX_TMP, kernel_argv

pytestmark = pytest.mark.sandbox

MB = 1024**2
LIMITS = Limits(file_bytes=2 * MB, open_files=64, tmp_bytes=8 * MB)

PROBE = textwrap.dedent("""
    import errno, json, os, sys

    def write(path, size=1):
        try:
            with open(path, "wb") as f:
                f.write(b"x" * size)
            return "ok"
        except OSError as e:
            return errno.errorcode.get(e.errno, str(e.errno))

    def files(n):
        opened = []
        try:
            for _ in range(n):
                opened.append(open(os.devnull))
            return "ok"
        except OSError as e:
            return errno.errorcode.get(e.errno, str(e.errno))
        finally:
            for f in opened:
                f.close()

    targets = json.loads(sys.argv[1])
    out = {name: write(path) for name, path in targets["write"].items()}
    out["file_under_limit"] = write(os.path.join(targets["cwd"], "a"), targets["fsize"] - 1)
    os.remove(os.path.join(targets["cwd"], "a"))
    out["file_over_limit"] = write(os.path.join(targets["cwd"], "b"), targets["fsize"] + 1)
    os.remove(os.path.join(targets["cwd"], "b"))
    # 3 descriptors are open already (stdin, stdout, stderr)
    out["files_at_limit"] = files(targets["nofile"] - 3)
    out["files_over_limit"] = files(targets["nofile"] - 2)
    chunk = targets["fsize"] - 1
    written, result = 0, "ok"
    while result == "ok" and written < 2 * targets["tmp"]:
        result = write(os.path.join(targets["tmp_dir"], f"t{written}"), chunk)
        written += chunk
    out["tmp_filled_at"] = written
    out["tmp_full"] = result
    out["uid"] = os.getuid()
    with open("/proc/self/mountinfo") as f:
        out["mountinfo"] = f.read()
    print(json.dumps(out))
""")


@pytest.fixture(scope="module")
def probed():
    """What the probe saw inside the sandbox, and the paths it was asked about."""
    bwrap = sandbox.bwrap_path()
    uid = sandbox.allocate_uid()
    with tempfile.TemporaryDirectory(prefix="agx-mounts-") as parent:
        ipc_dir = os.path.join(parent, "k")
        os.mkdir(ipc_dir)
        os.chmod(ipc_dir, 0o777)  # as Kernel.start leaves it for the kernel to bind its sockets
        targets = {
            "write": {
                "usr": "/usr/agx-probe",
                "etc": "/etc/agx-probe",
                "prefix": f"{sys.prefix}/agx-probe",
                "base_prefix": f"{sys.base_prefix}/agx-probe",
                "root": "/agx-probe",
                "ipc_dir": f"{ipc_dir}/agx-probe",
                "cwd": f"{SANDBOX_CWD}/agx-probe",
                "tmp": f"{SANDBOX_TMP}/agx-probe",
            },
            "cwd": SANDBOX_CWD,
            "tmp_dir": SANDBOX_TMP,
            "fsize": LIMITS.file_bytes,
            "nofile": LIMITS.open_files,
            "tmp": LIMITS.tmp_bytes,
        }
        argv = kernel_argv([sys.executable, "-c", PROBE, json.dumps(targets)], LIMITS,
                           sandbox=True, uid=uid, ipc_dir=ipc_dir, bwrap=bwrap)
        try:
            done = subprocess.run(argv, capture_output=True, text=True, timeout=60)
        finally:
            sandbox.release_uid(uid)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout), uid, ipc_dir


@pytest.mark.parametrize("root", ["usr", "etc", "prefix", "base_prefix", "root"])
def test_roots_are_read_only(probed, root):
    assert probed[0][root] in ("EROFS", "EACCES", "ENOENT"), probed[0][root]


@pytest.mark.parametrize("place", ["ipc_dir", "cwd", "tmp"])
def test_the_socket_directory_and_the_private_tmp_are_writable(probed, place):
    assert probed[0][place] == "ok"


def test_the_process_runs_under_the_uid_it_was_given(probed):
    assert probed[0]["uid"] == probed[1] != 0


def test_file_size_limit(probed):
    assert probed[0]["file_under_limit"] == "ok"
    assert probed[0]["file_over_limit"] == "EFBIG"


def test_open_file_limit(probed):
    assert probed[0]["files_at_limit"] == "ok"
    assert probed[0]["files_over_limit"] == "EMFILE"


def test_tmpfs_limit(probed):
    assert probed[0]["tmp_full"] == "ENOSPC"
    # full within one chunk of its size, never past it
    assert LIMITS.tmp_bytes - LIMITS.file_bytes <= probed[0]["tmp_filled_at"] \
        <= LIMITS.tmp_bytes + LIMITS.file_bytes


# ---------------------------------------------------------------------- the mount table
def _unescape(path: str) -> str:
    """A mountinfo path (spaces, tabs, newlines and backslashes as octal escapes)."""
    return re.sub(r"\\([0-7]{3})", lambda m: chr(int(m.group(1), 8)), path)


def _mounts(mountinfo: str) -> dict[str, set[str]]:
    """mount point -> its per-mount options (``ro``/``rw``, ...), the last mount on top."""
    table = {}
    for line in mountinfo.splitlines():
        fields = line.split()
        if fields:
            table[_unescape(fields[4])] = set(fields[5].split(","))
    return table


def _read_only_roots() -> list[str]:
    """What the sandbox means to bind read-only: /usr, /etc, the real top-level directories of
    the host's root (/bin, /lib, ... when not symlinks into /usr) and the Python roots
    (:func:`sandbox._python_roots`, the list ``bwrap_args`` binds)."""
    tops = [t for t in ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32")
            if os.path.isdir(t) and not os.path.islink(t)]
    return ["/usr", "/etc", *tops, *sandbox._python_roots()]


def _under(path: str, root: str) -> bool:
    return path == root or path.startswith(root.rstrip("/") + "/")


def test_the_mount_table_is_the_intended_one_and_its_roots_are_read_only(probed):
    table = _mounts(probed[0]["mountinfo"])
    ipc_dir = probed[2]
    read_only = _read_only_roots()
    writable = [SANDBOX_TMP, ipc_dir]
    masked = sandbox._masked_project_dirs(sandbox._python_roots())  # empty tmpfs over ours
    assert any(_under(sys.prefix, r) for r in read_only)  # the venv is among them
    for point in read_only + writable + ["/", "/proc", "/dev"]:
        assert point in table, (point, sorted(table))
    for point, options in table.items():
        if point in masked:
            continue
        if any(_under(point, r) for r in read_only):  # a root, or a host mount under one
            assert "ro" in options, (point, options)
        elif point in writable:
            assert "rw" in options, (point, options)
        else:  # bwrap's own: the new root, a private /proc and a minimal /dev
            assert point == "/" or _under(point, "/proc") or _under(point, "/dev"), \
                f"{point} is mounted in the sandbox but is not meant to be"
    assert "rw" in table[SANDBOX_TMP] and "rw" in table[ipc_dir]

