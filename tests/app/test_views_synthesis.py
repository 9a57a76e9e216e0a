"""The Synthesis tab without a browser: the worked example of section 3.2, the structures and
broken conditions of the core's CASSoM, the enumeration within a bound, bad input refused."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sessions import last_log, typed

from app.views.synthesis import MAX_LISTED, SynthesisView
from hybridpm.synthesis.cassom import PLATFORM_SHAPES, enumerate_structures, synthesize, violations


def set_synthesis(session, lambda_, dof, counts) -> None:
    """Set the inputs; non-zero counts first, so no step leaves every count at zero."""
    panel = session.view(SynthesisView)
    typed(session, panel.inputs["lambda_"], lambda_)
    typed(session, panel.inputs["dof"], dof)
    order = sorted(PLATFORM_SHAPES, key=lambda k: counts[k] == 0)
    for name in order:
        typed(session, panel.inputs[name], counts[name])


def test_synthesis_starts_at_the_worked_example_of_section_3_2(session):
    panel = session.view(SynthesisView)
    set_synthesis(
        session, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2}
    )
    s = panel.structure
    # The thesis's numbers: N = 16, C = 5, b = 11, L = 8, j = 48, j_b = 4 with 4 extra.
    assert (s.platform_joints, s.connections, s.branches, s.loops, s.joints) == (16, 5, 11, 8, 48)
    assert (s.joints_per_branch, s.extra_joints, s.vacant_branches) == (4, 4, 6)
    text = panel.result.content
    for row in [
        "| connections C | 5 |",
        "| branches b | 11 |",
        "| vacant branches b_v | 6 |",
        "| loops L | 8 |",
        "| joints j | 48 |",
        "| links n | 40 |",
        "| branch split | 4 with 5 joints, 7 with 4 joints |",
    ]:
        assert row in text
    assert "class 3, type 4-6-6, kind 5, order 6" in text
    assert "hybridpm synth --lambda 6 --dof 6 --quadrilaterals 1 --hexagons 2" in (
        panel.command.content
    )


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    lambda_=st.integers(2, 6),
    dof=st.integers(0, 8),
    counts=st.lists(st.integers(0, 3), min_size=4, max_size=4).filter(any),
)
def test_synthesis_shows_the_core_structure_or_its_broken_conditions(session, lambda_, dof, counts):
    panel = session.view(SynthesisView)
    named = dict(zip(PLATFORM_SHAPES, counts, strict=True))
    set_synthesis(session, lambda_, dof, named)
    B = sum(counts)
    N = int(np.dot(counts, [3, 4, 5, 6]))
    problems = violations(lambda_, dof, B, N)
    if problems:
        assert panel.structure is None and panel.problems == problems
        assert panel.result.content.startswith(f"**Invalid specification** (B = {B}, N = {N})")
        for p in problems:
            assert f"- {p}" in panel.result.content
    else:
        expected = synthesize(lambda_, dof, *counts)
        assert panel.structure == expected
        assert f"| joints j | {expected.joints} |" in panel.result.content
        assert f"| loops L | {expected.loops} |" in panel.result.content


def test_bad_synthesis_input_is_rejected_and_the_last_value_kept(session):
    panel = session.view(SynthesisView)
    set_synthesis(
        session, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2}
    )
    for name, bad, call in [
        ("triangles", -1, lambda: synthesize(6, 6, -1, 1, 0, 2)),
        ("lambda_", 7, lambda: synthesize(7, 6, 0, 1, 0, 2)),
        ("dof", -2, lambda: synthesize(6, -2, 0, 1, 0, 2)),
    ]:
        with pytest.raises(ValueError) as core:
            call()
        kept = panel.inputs[name].value
        typed(session, panel.inputs[name], bad)
        assert str(core.value) in last_log(session)
        assert panel.inputs[name].value == kept == panel.values[name]
    typed(session, panel.inputs["quadrilaterals"], 0)
    typed(session, panel.inputs["hexagons"], 0)  # would leave no platform at all
    assert "at least one platform is needed" in last_log(session)
    assert panel.inputs["hexagons"].value == 2 and panel.structure.platforms == 2


def test_enumeration_lists_exactly_the_valid_structures_within_a_bound(session):
    panel = session.view(SynthesisView)
    set_synthesis(
        session, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2}
    )
    panel.enumerate_toggle.value = True
    typed(session, panel.max_platforms, 3)
    expected = enumerate_structures(6, 6, 3)
    assert panel.found == expected
    rows = [line for line in panel.listing.content.splitlines() if line.startswith("| ")]
    assert len(rows) == 1 + min(len(expected), MAX_LISTED)  # the header row and the structures
    for s, row in zip(expected, rows[1:], strict=False):
        assert row.startswith(f"| {s.platforms} | {' | '.join(map(str, s.shape_counts))} |")
    assert f"**{len(expected)} valid structures** with at most 3 platforms" in panel.listing.content
    # Every listed structure satisfies every condition; the worked example is among them.
    assert all(not violations(6, 6, s.platforms, s.platform_joints) for s in panel.found)
    assert synthesize(6, 6, 0, 1, 0, 2) in panel.found
    # A wide bound is listed in part, and says so.
    typed(session, panel.max_platforms, 12)
    assert len(panel.found) == len(enumerate_structures(6, 6, 12)) > MAX_LISTED
    assert f"the first {MAX_LISTED} shown" in panel.listing.content
    # Out of the core's range: rejected with its message, the last bound kept.
    with pytest.raises(ValueError) as core:
        enumerate_structures(6, 6, 31)
    typed(session, panel.max_platforms, 31)
    assert str(core.value) in last_log(session) and panel.max_platforms.value == 12
    # Changing lambda lists its structures at once; switching off clears the list.
    typed(session, panel.inputs["lambda_"], 3)
    assert panel.found == enumerate_structures(3, 6, 12)
    panel.enumerate_toggle.value = False
    assert panel.found == [] and panel.listing.content == ""
    assert not panel.max_platforms.visible
