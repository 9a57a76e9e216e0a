"""Starting the app from the command line: URL printed, page served, Ctrl-C and SIGTERM stop
it; an address it cannot listen on fails at once with one line and exit code 2.

The programs run as processes where the process matters (signals, the exit code a shell
sees); the refusals run their entry points in this process (the same code, without seconds
of start-up per case)."""

import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import numpy as np
import pytest

import app.main as app_main
from hybridpm.cli.main import main as cli_main

#: The entry points of ``python -m app`` and ``hybridpm serve``.
ENTRIES = {"app": app_main.main, "serve": lambda argv: cli_main(["serve", *argv])}


def _sigint_ignored() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize(
    "command, stop",
    [(["-m", "app"], signal.SIGINT), (["-m", "hybridpm.cli", "serve"], signal.SIGTERM)],
)
def test_the_app_serves_on_loopback_and_stops_on_ctrl_c_or_sigterm(command, stop):
    # Ctrl-C even with SIGINT ignored: a child inherits that from a test runner or a shell
    # script that starts the app so, and the server must still stop on it.
    proc = subprocess.Popen(
        [sys.executable, *command, "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=_sigint_ignored if stop == signal.SIGINT else None,
    )
    try:
        deadline = time.monotonic() + 60
        url = None
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            found = re.search(r"hybridpm is running at (http://127\.0\.0\.1:\d+)", line)
            url = found and found.group(1)
        assert url, "no URL printed"
        with urllib.request.urlopen(url, timeout=30) as response:
            assert response.status == 200 and b"<html" in response.read().lower()
        proc.send_signal(stop)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0 and "stopping" in out and "Traceback" not in out
    finally:
        if proc.poll() is None:
            proc.kill()


def _refused(capsys, entry: str, args: list[str], one_line: bool = True) -> str:
    """stderr of a start that must fail at once with exit code 2 (and one line: not a usage
    error, which argparse prints below the usage)."""
    try:
        code = ENTRIES[entry](args)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, err
    assert "Traceback" not in err and (len(err.strip().splitlines()) == 1 or not one_line)
    assert "running at" not in out
    return err


@pytest.mark.parametrize(
    "entry, args, needle",
    [
        ("app", ["--port", "70000"], "port must be in 0..65535"),
        ("serve", ["--port", "-1"], "port must be in 0..65535"),
        (
            "app",
            ["--host", "10.255.255.1", "--port", "0", "--token"],
            "not an address of this machine",
        ),
        ("app", ["--host", "no-such-host.invalid", "--port", "0", "--token"], "cannot resolve"),
    ],
)
def test_an_address_it_cannot_listen_on_fails_at_once(capsys, entry, args, needle):
    assert needle in _refused(capsys, entry, args)


def test_a_taken_port_is_an_error_not_the_next_port():
    # As a process: the exit code and the one line are what a shell sees.
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run(
            [sys.executable, "-m", "app", "--port", str(port)],
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert f"127.0.0.1:{port}" in proc.stderr and "already in use" in proc.stderr
    assert "Traceback" not in proc.stderr and "running at" not in proc.stdout


def test_a_refused_start_is_told_before_the_server_is_loaded():
    # The server's imports take seconds: "at once" means before them.
    script = (
        "import sys; from app.main import main; code = main(['--port', '70000']); "
        "print('app.server' in sys.modules, code)"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.stdout.split() == ["False", "2"], proc.stderr
    assert "port must be in 0..65535" in proc.stderr


def test_a_port_taken_after_the_check_stops_the_server_viser_moved(monkeypatch):
    # The port is taken between the check and viser's bind: viser takes the next port.
    monkeypatch.setattr(app_main, "check_address", lambda host, port: None)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(app_main.StartError, match="already in use"):
            app_main.start("127.0.0.1", port)
        with socket.socket() as probe:  # nothing is left listening on the next port
            assert probe.connect_ex(("127.0.0.1", port + 1)) != 0


def test_a_start_state_from_a_design_file_and_a_pose(tmp_path, make_session):
    from hybridpm.io.designfile import write_design
    from hybridpm.model.design import Design

    path = tmp_path / "d.json"
    write_design(path, Design(900.0, 1600.0, 1800.0))
    design, pose = app_main.start_state(path, [10, -20, 1400, 0, 5, -3])
    assert (design.inner_radius, design.outer_radius, design.stroke) == (900, 1600, 1800)
    np.testing.assert_allclose(pose, [10, -20, 1400, 0, np.radians(5), np.radians(-3)])
    session = make_session(design=design, pose=pose)
    np.testing.assert_allclose(session.state.pose, pose)
    assert session.state.design.outer_radius == 1600
    assert session.state.pose_state.reachable


@pytest.mark.parametrize(
    "design_text, pose, needle",
    [
        (None, ["0", "0", "5000", "0", "0", "0"], "--pose z must lie in [0, 4000]"),
        (None, ["0", "0", "1500", "0", "200", "0"], "--pose pitch must lie in [-180, 180]"),
        ('{"inner_radius": 1000}', None, "missing field 'outer_radius'"),
        ("not json", None, "not valid JSON"),
        ("", None, "cannot read"),
    ],
)
def test_a_bad_start_state_is_a_usage_error(capsys, tmp_path, design_text, pose, needle):
    args = ["--port", "0"]
    if design_text is not None:
        path = tmp_path / "d.json"
        if design_text:
            path.write_text(design_text)
        args += ["--design", str(path)]
    if pose is not None:
        args += ["--pose", *pose]
    assert needle in _refused(capsys, "app", args, one_line=False)


def test_a_ctrl_c_as_the_address_is_printed_still_stops_the_server(monkeypatch, capsys):
    import builtins

    class Running:
        url, stopped = "http://127.0.0.1:1/", False

        def stop(self):
            self.stopped = True

    running = Running()
    monkeypatch.setattr(app_main, "start", lambda host, port, **options: running)
    real_print = builtins.print

    def interrupted(*args, **kwargs):
        if args and "running at" in str(args[0]):
            raise KeyboardInterrupt  # the signal of a user (or a test) who read the address
        real_print(*args, **kwargs)

    monkeypatch.setattr(builtins, "print", interrupted)
    try:
        code = app_main.serve("127.0.0.1", 0)
    except KeyboardInterrupt:
        pytest.fail("the interrupt escaped serve() and the server was left running")
    assert code == 0 and running.stopped
