"""Sandboxed notebook execution: run a notebook in a fresh kernel and get plain data back.

This layer knows nothing of solvers, assignments or gradebooks. Use :func:`run_notebook` for
one notebook, :func:`run_notebooks` for many in parallel, and :func:`sandbox_status` to learn
whether bubblewrap works on this machine (:func:`require_sandbox` raises if it does not).
"""

from .outcomes import CellOutcome, Limits, RunResult
from .runner import run_notebook, run_notebooks
from .sandbox import SandboxUnavailable, require_sandbox, sandbox_status

__all__ = [
    "CellOutcome",
    "Limits",
    "RunResult",
    "SandboxUnavailable",
    "run_notebook",
    "run_notebooks",
    "require_sandbox",
    "sandbox_status",
]
