"""What the page's keyboard and address do to a session: :class:`Shortcuts`.

The page script (``app/client.js``) sends, through a hidden text box, a JSON object with
running totals since the page opened: ``nudge`` (six signed counts of arrow presses, one per
pose entry), ``space`` and ``escape`` (presses), a sequence number ``seq`` and, once,
``open`` (the page's query string, for a share link).  Totals rather than single presses,
because the browser sends only the latest value of a box and the server runs messages on a
pool of threads: a message may stand in for others the server never saw, or arrive before
an older one, and the difference of totals is still right.
"""

from __future__ import annotations

import json
import math
from urllib.parse import parse_qs

import numpy as np

from hybridpm.io.statecode import decode_state
from hybridpm.model.units import pose_from_display

from .pose import pose_ranges

#: Longest message read (characters).
MAX_MESSAGE = 8_192
#: Default nudge of an arrow press: mm for x, y, z; degrees for roll, pitch, yaw.
DEFAULT_STEP = (1.0, 1.0)
#: Largest nudge step (mm or deg).
MAX_STEP = 100.0
#: Largest count of presses one message may add (a held key repeats some 30 times a second).
MAX_PRESSES = 10_000
KEYS_HELP = (
    "Arrows nudge x (left, right) and y (up, down); with Shift z (up, down) and yaw; with "
    "Ctrl roll and pitch. Space starts or stops the demonstration, Escape stops any motion."
)


def key_step(mm: float, deg: float) -> tuple[float, float]:
    """A valid key step: ``mm`` for x, y, z and ``deg`` for the angles, each in
    (0, :data:`MAX_STEP`], else ValueError."""
    mm, deg = float(mm), float(deg)
    for value, unit in ((mm, "mm"), (deg, "deg")):
        if not (math.isfinite(value) and 0.0 < value <= MAX_STEP):
            raise ValueError(f"a key step must lie in (0, {MAX_STEP:g}] {unit}")
    return mm, deg


def _count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or abs(value) > 2**53:
        raise ValueError(f"{name} must be an integer")
    return value


class Shortcuts:
    """Applies the page script's messages to a session.

    Parameters
    ----------
    state : SessionState
    """

    def __init__(self, state):
        self.state = state
        self.step = DEFAULT_STEP
        self._seq = 0
        self._nudge = np.zeros(6, dtype=int)
        self._space = 0
        self._escape = 0
        self._opened = False

    def set_step(self, mm: float, deg: float) -> None:
        """The pose change of one arrow press (see :func:`key_step`)."""
        self.step = key_step(mm, deg)

    def receive(self, text: str) -> None:
        """Apply one message of the page script; ValueError for a malformed one (nothing
        changes then), a refused nudge is told to the user."""
        if len(text) > MAX_MESSAGE:
            raise ValueError(f"a page message is at most {MAX_MESSAGE} characters")
        try:
            data = json.loads(text)
        except (ValueError, RecursionError) as exc:
            raise ValueError(f"not a page message ({exc})") from None
        if not isinstance(data, dict):
            raise ValueError("a page message is an object")
        seq = _count(data.get("seq"), "seq")
        nudge = data.get("nudge")
        if not isinstance(nudge, list) or len(nudge) != 6:
            raise ValueError("nudge must be six integers")
        nudge = np.array([_count(v, "nudge") for v in nudge], dtype=int)
        space = _count(data.get("space"), "space")
        escape = _count(data.get("escape"), "escape")
        opening = data.get("open")
        with self.state.changing():
            if isinstance(opening, str) and not self._opened:
                self._opened = True
                self.open(opening)
            if seq <= self._seq:
                return  # older than one applied already: its presses are in that one's totals
            presses = nudge - self._nudge
            pressed_space, pressed_escape = space - self._space, escape - self._escape
            if np.any(np.abs(presses) > MAX_PRESSES) or not (
                0 <= pressed_space <= MAX_PRESSES and 0 <= pressed_escape <= MAX_PRESSES
            ):
                raise ValueError("a page message's totals must grow by a few presses")
            self._seq, self._nudge, self._space, self._escape = seq, nudge, space, escape
            if pressed_escape:
                self.state.stop_motion("Escape")
            if pressed_space % 2:
                if self.state.demo_running:
                    self.state.stop_demo("Space")
                else:
                    self.state.start_demo()
            if presses.any():
                self.nudge(presses)

    def nudge(self, presses: np.ndarray) -> None:
        """Move the pose by ``presses`` (6,) steps, as the pose sliders do: the command in
        the tool frame when one is set (turns about its pivot); a pose out of range is
        refused and said."""
        mm, deg = self.step
        delta = pose_from_display(presses * np.array([mm] * 3 + [deg] * 3))
        try:
            self.state.set_command(self.state.command + delta, source="user")
        except ValueError as exc:
            self.state.warn("Key nudge refused", f"{exc}; the pose is kept")

    def open(self, query: str) -> None:
        """Start from the state of a share link's query (``?state=CODE&mode=...``); a bad
        code is told to the user and the session keeps its start."""
        try:
            codes = parse_qs(query.lstrip("?"), max_num_fields=16).get("state")
            if not codes:
                return
            design, pose, tool = decode_state(codes[0])
            ranges = pose_ranges(design)
            if np.any(pose < ranges[:, 0]) or np.any(pose > ranges[:, 1]):
                raise ValueError("the link's pose is outside the pose ranges of its design")
            self.state.set_design(design)
            self.state.set_tool(tool)
            self.state.set_pose(pose, source="user")
        except ValueError as exc:
            self.state.warn("Share link not opened", str(exc))
            return
        self.state.say("Opened the shared state of the link")
