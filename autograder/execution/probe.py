"""The sandbox probe: run inside a sandbox like a kernel's, it says whether the sandbox holds.

:func:`autograder.execution.sandbox.sandbox_status` runs this file's source as
``python -c <source> <arguments as JSON>`` under the kernel's own bwrap command line (the
sandbox hides this package, so the file is read, not imported). It checks what the sandbox
promises a kernel: the project's packages cannot be imported and ipykernel can, the uid is
not root, none of the given host paths exists, no socket reaches 127.0.0.1, and the cwd is
writable. It prints :data:`OK` when all hold, else exits with status 1 and one sentence on
stderr saying which does not. Standard library only.

Examples
--------
>>> verdict(packages=["json"], hidden=[])
"the project's packages are importable inside the sandbox: json"
"""

from __future__ import annotations

import importlib.util
import json
import os
import socket
import sys

#: What the probe prints when the sandbox holds.
OK = "sandbox-ok"
#: Where a socket must not connect (the discard port of loopback: any answer, even a refusal
#: after a connect, would be the network).
ADDRESS = ("127.0.0.1", 9)


def verdict(packages: list[str], hidden: list[str], address: tuple[str, int] = ADDRESS) -> str:
    """The first promise the sandbox breaks, as a sentence, or "" when it keeps them all.

    Parameters
    ----------
    packages
        Top-level packages that must not be importable (the project's own).
    hidden
        Host paths that must not exist inside.
    address
        Where a TCP connection must fail.

    Returns
    -------
    str
        The sentence, or "" (and then the file ``probe`` exists in the cwd).
    """
    bad = [n for n in packages if importlib.util.find_spec(n) is not None]
    if bad:
        return "the project's packages are importable inside the sandbox: " + ", ".join(bad)
    if importlib.util.find_spec("ipykernel") is None:
        return "ipykernel is not importable inside the sandbox"
    if os.getuid() == 0:
        return "the kernel would run as root"
    for path in hidden:
        if os.path.lexists(path):
            return "the sandbox shows " + path
    try:
        socket.create_connection(address, timeout=1).close()
    except OSError:
        pass
    else:
        return "the sandbox reaches the network"
    open(os.path.join(os.getcwd(), "probe"), "w").close()  # the kernel's cwd must be writable
    return ""


def main(argv: list[str]) -> None:
    """Run the probe on ``argv[0]``, the JSON ``{"packages": [...], "hidden": [...]}``.

    Prints :data:`OK`, or exits with the broken promise's sentence (status 1).
    """
    given = json.loads(argv[0])
    why = verdict(given["packages"], given["hidden"])
    if why:
        sys.exit(why)
    print(OK)


if __name__ == "__main__":  # python -c <this file's source> <JSON>: sys.argv[0] is "-c"
    main(sys.argv[1:])
