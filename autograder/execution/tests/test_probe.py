"""The sandbox probe (:mod:`autograder.execution.probe`): each verdict under controlled
conditions, in-process; then as :func:`autograder.execution.sandbox.probe_argv` ships it, in a
plain subprocess and inside bubblewrap."""

from __future__ import annotations

import importlib.util
import json
import os
import socket
import subprocess

import pytest

from autograder.execution import probe, sandbox


@pytest.fixture
def unprivileged(monkeypatch, tmp_path):
    """A non-root uid and a writable cwd, so the checks after the uid's are reached here."""
    monkeypatch.setattr(probe.os, "getuid", lambda: 1000)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_a_sandbox_that_holds_gets_an_empty_verdict_and_a_file_in_its_cwd(unprivileged):
    assert probe.verdict(["no_such_package_here"], [str(unprivileged / "absent")]) == ""
    assert (unprivileged / "probe").is_file()


def test_importable_project_packages_are_named(unprivileged):
    assert probe.verdict(["json", "no_such_package_here", "email"], []) == (
        "the project's packages are importable inside the sandbox: json, email")


def test_a_missing_ipykernel_is_said(unprivileged, monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(probe.importlib.util, "find_spec",
                        lambda name: None if name == "ipykernel" else real(name))
    assert probe.verdict([], []) == "ipykernel is not importable inside the sandbox"


def test_root_is_refused(monkeypatch, tmp_path):
    monkeypatch.setattr(probe.os, "getuid", lambda: 0)
    monkeypatch.chdir(tmp_path)  # a wrong verdict would go on and write its file here
    assert probe.verdict([], []) == "the kernel would run as root"


def test_a_visible_host_path_is_named_even_a_dangling_link(unprivileged):
    link = unprivileged / "link"
    link.symlink_to(unprivileged / "nowhere")
    assert probe.verdict([], [str(unprivileged / "absent"), str(link)]) == (
        f"the sandbox shows {link}")


def test_a_socket_that_connects_is_the_network(unprivileged):
    with socket.create_server(("127.0.0.1", 0)) as server:
        address = server.getsockname()
        assert probe.verdict([], [], address) == "the sandbox reaches the network"
    assert probe.verdict([], [], address) == ""  # closed: refused, as port 9 in the sandbox


def _shipped(packages, hidden, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(sandbox.probe_argv(packages, hidden), capture_output=True, text=True,
                          timeout=60, cwd=cwd, stdin=subprocess.DEVNULL)


def test_the_shipped_probe_reads_its_json_argument_and_exits_with_the_sentence(tmp_path):
    done = _shipped(["json"], [], tmp_path)
    assert (done.returncode, done.stdout) == (1, "")
    assert done.stderr.strip() == "the project's packages are importable inside the sandbox: json"
    odd = str(tmp_path / "it's \"quoted\" {and braced}")  # any path travels as it is
    os.mkdir(odd)
    done = _shipped([], [odd], tmp_path)
    expected = "the kernel would run as root" if os.getuid() == 0 else f"the sandbox shows {odd}"
    assert done.stderr.strip() == expected


def test_the_argument_is_the_json_main_reads():
    argv = sandbox.probe_argv(("autograder", "solutions"), ["/home/x"])
    assert json.loads(argv[3]) == {"packages": ["autograder", "solutions"], "hidden": ["/home/x"]}
    assert argv[2] == open(probe.__file__, encoding="utf-8").read()


@pytest.mark.sandbox
def test_inside_bubblewrap_a_path_that_shows_fails_the_probe(monkeypatch):
    """The whole way: the source and its argument through bwrap, the verdict back as the
    status's sentence (/usr/bin is bound inside, so it shows)."""
    monkeypatch.setattr(sandbox, "_hidden_paths", lambda: ["/nonexistent-here", "/usr/bin"])
    sandbox._probe.cache_clear()
    try:
        assert sandbox.sandbox_status() == (
            False, "bwrap does not work here: the sandbox shows /usr/bin")
    finally:
        sandbox._probe.cache_clear()
    monkeypatch.undo()
    assert sandbox.sandbox_status()[0]
