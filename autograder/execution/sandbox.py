"""The bubblewrap command line that wraps a kernel, and a probe that it really works here.

The sandbox is built from an allow-list, not by hiding what we know of: a fresh root holds
read-only ``/usr``, ``/etc`` and the Python installation (the venv and the interpreter it came
from), a private memory-backed ``/tmp`` that is also the cwd, ``/proc`` of a private PID
namespace, a minimal ``/dev``, and the one directory holding the kernel's unix sockets. The
repository, course directories, homes and every other path simply do not exist inside. There is
no network (not even loopback), and the kernel runs under a uid of its own, without
capabilities and with ``no_new_privs``, which is what makes ``RLIMIT_NPROC`` count (the kernel
exempts root from it even inside a user namespace; measured).

Examples
--------
>>> argv = kernel_argv(["python", "-c", "pass"], Limits(), sandbox=False, uid=None, ipc_dir="/x")
>>> argv[0].endswith("prlimit"), argv[-3:]
(True, ['python', '-c', 'pass'])
"""

from __future__ import annotations

import functools
import importlib.util
import json
import os
import secrets
import shutil
import subprocess
import sys
import threading
from pathlib import Path

from . import probe
from .outcomes import Limits

#: Environment variable naming the bwrap executable (tests point it at a broken one).
BWRAP_ENV = "AUTOGRADER_BWRAP"
#: Our own top-level packages, which the student's kernel must not be able to import.
PROJECT_PACKAGES = ("solutions", "autograder")
#: Inside the sandbox: the private /tmp, the cwd and HOME.
SANDBOX_TMP = "/tmp"
SANDBOX_CWD = "/tmp/work"

_UID_LOW, _UID_HIGH = 200_000_000, 400_000_000
_uids_in_use: set[int] = set()
_uid_lock = threading.Lock()


class SandboxUnavailable(RuntimeError):
    """bubblewrap cannot run a kernel here; the message says why. Never run unsandboxed instead."""


def bwrap_path() -> str:
    """The bwrap executable to use: ``$AUTOGRADER_BWRAP`` or ``bwrap`` on ``PATH``."""
    return os.environ.get(BWRAP_ENV) or shutil.which("bwrap") or "bwrap"


def _tool(name: str) -> str:
    found = shutil.which(name, path="/usr/bin:/bin:/usr/sbin:/sbin")
    if found is None:
        raise SandboxUnavailable(f"{name} (util-linux) is not installed")
    return found


def allocate_uid() -> int:
    """A uid no other run of this process uses and no process on the machine has.

    Each run gets its own uid so that ``RLIMIT_NPROC`` (counted per uid) is not shared between
    parallel runs, and so that every process left by a run can be found by uid.
    """
    import psutil

    with _uid_lock:
        busy = set(_uids_in_use)
    try:
        busy |= {p.info["uids"].real for p in psutil.process_iter(["uids"]) if p.info["uids"]}
    except psutil.Error:  # a process vanishing mid-scan is harmless here
        pass
    while True:
        uid = _UID_LOW + secrets.randbelow(_UID_HIGH - _UID_LOW)
        with _uid_lock:
            if uid not in busy and uid not in _uids_in_use:
                _uids_in_use.add(uid)
                return uid


def release_uid(uid: int) -> None:
    with _uid_lock:
        _uids_in_use.discard(uid)


def kernel_env(home: str) -> dict[str, str]:
    """The kernel's whole environment: nothing of the grader's (paths, tokens) leaks in."""
    bindir = os.path.dirname(sys.executable)
    return {
        "PATH": f"{bindir}:/usr/local/bin:/usr/bin:/bin",
        "HOME": home,
        "LANG": "C.UTF-8",
        "LC_ALL": "C.UTF-8",
        "TMPDIR": SANDBOX_TMP if home.startswith(SANDBOX_TMP) else os.path.dirname(home),
        "PYTHONNOUSERSITE": "1",
        "PYTHONDONTWRITEBYTECODE": "1",
        "MPLBACKEND": "agg",  # no figure rendering: grading needs values, not pictures
        "MPLCONFIGDIR": os.path.join(home, ".mpl"),
        "IPYTHONDIR": os.path.join(home, ".ipython"),
        # BLAS thread pools count against RLIMIT_NPROC and would exhaust it on a big machine.
        "OPENBLAS_NUM_THREADS": "1",
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
        "NUMEXPR_NUM_THREADS": "1",
        "PYDEVD_DISABLE_FILE_VALIDATION": "1",
        "TERM": "dumb",
    }


def _rlimit_args(limits: Limits) -> list[str]:
    cpu = int(limits.cpu_seconds)
    return [
        _tool("prlimit"),
        f"--cpu={cpu}:{cpu + 1}",  # SIGXCPU at the soft limit, SIGKILL a second later
        f"--as={int(limits.memory_bytes)}",
        f"--nproc={int(limits.max_processes)}",
        f"--fsize={int(limits.file_bytes)}",
        f"--nofile={int(limits.open_files)}",
        "--core=0",
        "--",
    ]


def _python_roots() -> list[str]:
    """The directories the interpreter needs: the venv and the installation it was made from."""
    roots: list[str] = []
    for p in (sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix):
        for q in (os.path.abspath(p), os.path.realpath(p)):
            if q not in roots:
                roots.append(q)
    # Keep only the outermost ones, and none already under /usr (bound as a whole).
    roots = [r for r in roots if not _under(r, "/usr")]
    return [r for r in roots if not any(o != r and _under(r, o) for o in roots)]


def _under(path: str, root: str) -> bool:
    return path == root or path.startswith(root.rstrip("/") + "/")


def _masked_project_dirs(roots: list[str]) -> list[str]:
    """Our packages, if a non-editable install put them inside a bound Python root."""
    masked = []
    for name in PROJECT_PACKAGES:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        for loc in (spec.submodule_search_locations or []) if spec else []:
            loc = os.path.realpath(loc)
            if any(_under(loc, r) or _under(loc, "/usr") for r in roots):
                masked.append(loc)
    return masked


def bwrap_args(bwrap: str, limits: Limits, ipc_dir: str) -> list[str]:
    """The bubblewrap part of the command line (everything before the setpriv wrapper)."""
    args = [
        bwrap,
        "--die-with-parent",
        "--new-session",  # no controlling terminal: no TIOCSTI into the grader's tty
        "--unshare-pid",
        "--unshare-net",
        "--unshare-ipc",
        "--unshare-uts",
        "--unshare-cgroup-try",
        "--hostname",
        "sandbox",
        "--clearenv",
    ]
    for k, v in kernel_env(SANDBOX_CWD).items():
        args += ["--setenv", k, v]
    args += ["--ro-bind", "/usr", "/usr"]
    for top in ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"):
        if os.path.islink(top):
            args += ["--symlink", os.readlink(top), top]
        elif os.path.isdir(top):
            args += ["--ro-bind", top, top]
    args += ["--ro-bind", "/etc", "/etc", "--proc", "/proc", "--dev", "/dev"]
    args += ["--size", str(int(limits.tmp_bytes)), "--perms", "1777", "--tmpfs", SANDBOX_TMP]
    args += ["--perms", "0777", "--dir", SANDBOX_CWD]
    roots = _python_roots()
    made = {"/", "/usr", "/etc", "/proc", "/dev", SANDBOX_TMP, SANDBOX_CWD}
    for root in roots:  # after /tmp, so a venv living under /tmp still shows
        args += _parents(root, made) + ["--ro-bind", root, root]
    for masked in _masked_project_dirs(roots):
        args += ["--tmpfs", masked]
    args += _parents(ipc_dir, made) + ["--bind", ipc_dir, ipc_dir]
    args += ["--chdir", SANDBOX_CWD, "--unsetenv", "JPY_PARENT_PID"]
    return args


def _parents(path: str, made: set[str]) -> list[str]:
    """``--dir`` for the missing ancestors of a mount point, traversable by the kernel's uid.

    bwrap would create them itself, but with mode 0700, which the unprivileged kernel cannot
    enter (measured).
    """
    args: list[str] = []
    parts = os.path.abspath(path).split("/")[1:-1]
    for i in range(len(parts)):
        parent = "/" + "/".join(parts[: i + 1])
        if parent not in made and not _under(parent, "/usr"):
            made.add(parent)
            args += ["--perms", "0755", "--dir", parent]
    return args


def kernel_argv(
    command: list[str],
    limits: Limits,
    *,
    sandbox: bool,
    uid: int | None,
    ipc_dir: str,
    bwrap: str | None = None,
) -> list[str]:
    """The full command line: [bwrap ... setpriv ...] prlimit ... command.

    In the sandbox, bwrap (as root) builds the mounts, ``setpriv`` drops to ``uid`` with no
    capabilities and ``no_new_privs``, ``prlimit`` sets the limits, then the kernel starts.
    """
    limited = _rlimit_args(limits) + command
    if not sandbox:
        return limited
    if uid is None:
        raise ValueError("a sandboxed kernel needs a uid of its own")
    drop = [
        _tool("setpriv"),
        f"--reuid={uid}",
        f"--regid={uid}",
        "--clear-groups",
        "--inh-caps=-all",
        "--bounding-set=-all",
        "--no-new-privs",
        "--",
    ]
    return bwrap_args(bwrap or bwrap_path(), limits, ipc_dir) + ["--"] + drop + limited


def probe_argv(packages: list[str] | tuple[str, ...], hidden: list[str]) -> list[str]:
    """The command that runs :mod:`.probe` with ``packages`` and ``hidden``: its source, read
    from its file (the sandbox hides this package), and its parameters as one JSON argument,
    never spliced into the code.

    >>> argv = probe_argv(("autograder",), ["/home/x"])
    >>> argv[1], argv[3]
    ('-c', '{"packages": ["autograder"], "hidden": ["/home/x"]}')
    """
    source = Path(probe.__file__).read_text(encoding="utf-8")
    given = json.dumps({"packages": list(packages), "hidden": list(hidden)})
    return [sys.executable, "-c", source, given]


def _hidden_paths(limit: int = 40) -> list[str]:
    """Host paths that must not exist inside: entries of the cwd, the homes and such.

    Ancestors of the bound Python roots do exist inside (as empty directories), so they and
    the roots themselves are left out.
    """
    roots = _python_roots()
    found: list[str] = []
    for top in (os.getcwd(), os.path.expanduser("~"), "/root", "/home", "/work", "/srv", "/mnt"):
        try:
            names = sorted(os.listdir(top))[:limit]
        except OSError:
            continue
        for name in names:
            path = os.path.join(top, name)
            keep = not any(_under(r, path) or _under(path, r) for r in roots)
            if keep and not _under(path, "/usr") and not _under(path, "/etc") and path not in found:
                found.append(path)
    return found


@functools.lru_cache(maxsize=8)
def _probe(bwrap: str) -> tuple[bool, str]:
    import tempfile

    if shutil.which(bwrap) is None:
        return False, f"bwrap not found: {bwrap!r} (install Debian's bubblewrap)"
    uid = allocate_uid()
    try:
        with tempfile.TemporaryDirectory(prefix="agx-probe-") as tmp:
            ipc = os.path.join(tmp, "k")
            os.mkdir(ipc)
            # The probe's own socket directory is bound inside on purpose: when the grader runs
            # from the temp directory (cwd /tmp) it is listed among the cwd's entries.
            hidden = [path for path in _hidden_paths() if not _under(path, tmp)]
            try:
                argv = kernel_argv(
                    probe_argv(PROJECT_PACKAGES, hidden),
                    Limits(),
                    sandbox=True,
                    uid=uid,
                    ipc_dir=ipc,
                    bwrap=bwrap,
                )
                done = subprocess.run(
                    argv, capture_output=True, text=True, timeout=30, stdin=subprocess.DEVNULL
                )
            except SandboxUnavailable as exc:
                return False, str(exc)
            except (OSError, subprocess.SubprocessError) as exc:
                return False, f"bwrap could not be run: {exc}"
    finally:
        release_uid(uid)
    if done.returncode == 0 and done.stdout.strip() == probe.OK:
        return True, f"bwrap works ({bwrap})"
    why = (done.stderr.strip() or done.stdout.strip() or f"exit {done.returncode}").splitlines()
    return False, f"bwrap does not work here: {why[-1][:300]}"


def sandbox_status(bwrap: str | None = None) -> tuple[bool, str]:
    """Try bubblewrap once, with the kernel's own sandbox, and say whether it works.

    The probe checks what the sandbox promises: the project's packages are not importable,
    ipykernel is, the uid is not root, the repository and homes are invisible, and no socket
    reaches 127.0.0.1. A success is remembered for this process; a failure is tried again.

    Examples
    --------
    >>> sandbox_status("/nonexistent/bwrap")
    (False, "bwrap not found: '/nonexistent/bwrap' (install Debian's bubblewrap)")
    """
    path = bwrap or bwrap_path()
    result = _probe(path)
    if not result[0]:
        _probe.cache_clear()
    return result


def require_sandbox() -> None:
    """Raise SandboxUnavailable, saying why, unless bubblewrap works here (the one check every
    sandboxed entry point makes before a student's code may run)."""
    works, why = sandbox_status()
    if not works:
        raise SandboxUnavailable(why)
