"""The Synthesis tab: structural synthesis of parallel manipulators (CASSoM, thesis chapter 3).

The inputs of ``hybridpm synth`` (lambda, W and the four platform counts); every change
shows the structural numbers, or the conditions of eq. (3.9) the specification breaks, and
optionally the list of every valid structure up to a number of platforms.
"""

from __future__ import annotations

import viser

from hybridpm.synthesis.cassom import (
    PLATFORM_JOINTS,
    PLATFORM_SHAPES,
    Structure,
    enumerate_structures,
    synthesize,
    violations,
)

from ..binding import SETTLE
from .base import View

#: Most structures the enumeration table shows.
MAX_LISTED = 40
#: The inputs: (label, initial value, hint); the platforms start at the worked example of
#: section 3.2 (one quadrilateral, two hexagons).
INPUTS = {
    "lambda_": ("lambda (workspace DOF)", 6, "6 spatial, 3 planar or spherical; 2 to 6"),
    "dof": ("W (mechanism DOF)", 6, "degrees of freedom; the number of vacant branches"),
    "triangles": ("Triangles", 0, "platforms with 3 joints"),
    "quadrilaterals": ("Quadrilaterals", 1, "platforms with 4 joints"),
    "pentagons": ("Pentagons", 0, "platforms with 5 joints"),
    "hexagons": ("Hexagons", 2, "platforms with 6 joints"),
}
INTRO = (
    "Structural numbers of a parallel manipulator from the DOF of its workspace (lambda), "
    "its own DOF (W) and the platforms it is built from (thesis chapter 3, CASSoM)."
)


def assess(values: dict) -> tuple[Structure | None, tuple[str, ...]]:
    """The structure of ``values`` (keys of ``INPUTS``), or the conditions it breaks.

    Returns (structure, ()) for a valid specification and (None, messages) when it breaks
    conditions of eq. (3.9) or the branch limit.  Raises ValueError for bad input values
    (out of range, not integers, no platform at all).
    """
    counts = [values[k] for k in PLATFORM_SHAPES]
    try:
        return synthesize(values["lambda_"], values["dof"], *counts), ()
    except ValueError as exc:
        # The counts' own errors (negative, not integers) are bad input, not conditions.
        if not all(isinstance(c, int) and c >= 0 for c in counts):
            raise
        joints = sum(c * k for c, k in zip(counts, PLATFORM_JOINTS, strict=True))
        try:
            problems = violations(values["lambda_"], values["dof"], sum(counts), joints)
        except ValueError:
            raise exc from None
        if not problems:
            raise
        return None, problems


def command_line(values: dict) -> str:
    """The ``hybridpm synth`` command of ``values``."""
    words = ["hybridpm synth", f"--lambda {values['lambda_']}", f"--dof {values['dof']}"]
    words += [f"--{k} {values[k]}" for k in PLATFORM_SHAPES if values[k]]
    return " ".join(words)


def _split(s: Structure) -> str:
    groups = {}
    for joints in s.branch_joints():
        groups[joints] = groups.get(joints, 0) + 1
    return ", ".join(f"{n} with {j} joints" for j, n in groups.items())


def structure_table(s: Structure) -> str:
    """Markdown of the structural numbers of ``s``."""
    rows = [
        ("platforms B", f"{s.platforms} with N = {s.platform_joints} joints"),
        ("connections C", s.connections),
        ("branches b", s.branches),
        ("vacant branches b_v", s.vacant_branches),
        ("loops L", s.loops),
        ("joints j", s.joints),
        (
            "joints per branch j_b",
            f"{s.joints_per_branch} ({s.extra_joints} branches take one extra)",
        ),
        ("links n", s.links),
        ("branch split", _split(s) if s.branches else "no branches"),
    ]
    lines = [f"**Valid structure**: {s.classification}", "", "| | |", "|---|---|"]
    lines += [f"| {name} | {value} |" for name, value in rows]
    return "\n".join(lines)


def listing_table(found: list[Structure], max_platforms: int) -> str:
    """Markdown table of enumerated structures, at most ``MAX_LISTED`` rows."""
    head = f"**{len(found)} valid structures** with at most {max_platforms} platforms"
    if not found:
        return head
    if len(found) > MAX_LISTED:
        head += f" (the first {MAX_LISTED} shown; lower Max platforms to see fewer)"
    lines = [
        head,
        "",
        "| B | tri | quad | pent | hex | C | b | L | j | j_b (extra) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in found[:MAX_LISTED]:
        cells = [s.platforms, *s.shape_counts, s.connections, s.branches, s.loops, s.joints]
        lines.append(
            "| "
            + " | ".join(str(c) for c in cells)
            + f" | {s.joints_per_branch} ({s.extra_joints}) |"
        )
    return "\n".join(lines)


class SynthesisView(View):
    """The CASSoM inputs, the structure or the broken conditions, and the listing."""

    title = "Synthesis"
    icon = viser.Icon.TOPOLOGY_STAR_RING

    def build(self) -> None:
        gui = self.gui
        #: The last accepted input values (valid as input; the structure may break conditions).
        self.values = {name: initial for name, (_, initial, _) in INPUTS.items()}
        self.structure: Structure | None = None
        self.problems: tuple[str, ...] = ()
        self.found: list[Structure] = []
        self._max_platforms = 3
        gui.add_markdown(INTRO)
        self.inputs = {}
        for name, (label, initial, hint) in INPUTS.items():
            handle = gui.add_number(label, initial, step=1, hint=hint)
            self.bind.on_change(
                handle,
                lambda name=name: self._on_input(name),
                settle=SETTLE,
                valid=lambda v, name=name: assess({**self.values, name: v}),
            )
            self.inputs[name] = handle
        self.result = gui.add_markdown("")
        self.command = gui.add_markdown("")
        self.enumerate_toggle = gui.add_checkbox(
            "List valid structures", False, hint="every platform combination of this lambda, W"
        )
        self.bind.on_change(self.enumerate_toggle, self._show)
        self.max_platforms = gui.add_number(
            "Max platforms", self._max_platforms, step=1, hint="largest B listed, 1 to 30"
        )
        self.bind.on_change(self.max_platforms, self._on_max_platforms, settle=SETTLE)
        self.listing = gui.add_markdown("")
        self._show()

    def _on_input(self, name: str) -> None:
        handle = self.inputs[name]
        candidate = {**self.values, name: handle.value}
        try:
            assess(candidate)
        except ValueError as exc:
            label = INPUTS[name][0]
            self.state.warn(
                f"Invalid {label}", f"{exc}; the previous value {self.values[name]} is kept"
            )
            self.bind.write(handle, self.values[name])
            return
        self.values = candidate
        self._show()

    def _on_max_platforms(self) -> None:
        value = self.max_platforms.value
        try:
            enumerate_structures(self.values["lambda_"], self.values["dof"], value)
        except ValueError as exc:
            self.state.warn(
                "Invalid Max platforms", f"{exc}; the previous value {self._max_platforms} is kept"
            )
            self.bind.write(self.max_platforms, self._max_platforms)
            return
        self._max_platforms = value
        self._show()

    def _show(self) -> None:
        self.structure, self.problems = assess(self.values)
        if self.structure is not None:
            self.result.content = structure_table(self.structure)
        else:
            counts = [self.values[k] for k in PLATFORM_SHAPES]
            joints = sum(c * k for c, k in zip(counts, PLATFORM_JOINTS, strict=True))
            self.result.content = "\n".join(
                [f"**Invalid specification** (B = {sum(counts)}, N = {joints}):", ""]
                + [f"- {p}" for p in self.problems]
            )
        self.command.content = f"`{command_line(self.values)}`"
        self.max_platforms.visible = bool(self.enumerate_toggle.value)
        if self.enumerate_toggle.value:
            self.found = enumerate_structures(
                self.values["lambda_"], self.values["dof"], self._max_platforms
            )
            self.listing.content = listing_table(self.found, self._max_platforms)
        else:
            self.found = []
            self.listing.content = ""
