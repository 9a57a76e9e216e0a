"""Helpers of the tests that drive a session's views without a browser."""

from __future__ import annotations

from browser import wait_for


def press(button) -> None:
    """A click: viser runs a button's callbacks when its value is set."""
    button.value = True


def typed(session, handle, value) -> None:
    """A value typed into a box, applied once the typing pauses."""
    handle.value = value
    session.binder.settle(handle)


def last_log(session) -> str:
    """The session's latest log line."""
    return session.state.log[-1]


def wait(job, timeout: float = 30.0, what: str = "the job") -> None:
    """Until ``job`` (a view's background job, or anything with ``busy``) is done;
    ``what`` names it when it times out."""
    wait_for(lambda: not job.busy, timeout=timeout, what=what)
