"""Starting the app from the command line: URL printed, page served, Ctrl-C stops it."""

import re
import signal
import subprocess
import sys
import time
import urllib.request

import pytest


@pytest.mark.parametrize("command", [["-m", "app"], ["-m", "hybridpm.cli", "serve"]])
def test_the_app_serves_on_loopback_and_stops_on_ctrl_c(command):
    proc = subprocess.Popen(
        [sys.executable, *command, "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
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
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0 and "stopping" in out
    finally:
        if proc.poll() is None:
            proc.kill()


def test_a_bad_port_is_a_usage_error():
    proc = subprocess.run(
        [sys.executable, "-m", "app", "--port", "70000"], capture_output=True, text=True
    )
    assert proc.returncode == 2 and "port must be in 0..65535" in proc.stderr
