"""Structural synthesis (thesis chapter 3, CASSoM) and the ``hybridpm synth`` command."""

import itertools
import json
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import DEFAULT

from hybridpm.cli.main import main
from hybridpm.kinematics.jacobian import constraint_jacobians
from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.synthesis.cassom import (
    enumerate_structures,
    independent_loops,
    mobility,
    synthesize,
    violations,
)

SHAPES = ("triangles", "quadrilaterals", "pentagons", "hexagons")


def reference_failures(lam, dof, counts):
    """Conditions of eq. (3.9) broken, written straight from the thesis text (not the module)."""
    B = sum(counts)
    N = 3 * counts[0] + 4 * counts[1] + 5 * counts[2] + 6 * counts[3]
    C = Fraction(N - dof, 2)  # b_v = N - 2C with b_v = W
    failed = set()
    if not 3 * B <= N <= lam * B:
        failed.add("condition 1")
    if not B - 1 <= C <= Fraction(N, 2) - 1:
        failed.add("condition 2")
    if C.denominator != 1:
        failed.add("condition 7")
    elif math.ceil(lam * (N - C - B) / (N - C)) > 5:
        failed.add("branch")
    return failed


def reference_numbers(lam, dof, counts):
    """(C, b, b_v, L, j, j_b, extra) by the worked example's steps."""
    N = 3 * counts[0] + 4 * counts[1] + 5 * counts[2] + 6 * counts[3]
    C = (N - dof) // 2
    b = N - C
    L = N - C - sum(counts)
    j = lam * L
    return C, b, N - 2 * C, L, j, j // b, j - (j // b) * b


def numbers(s):
    return (
        s.connections,
        s.branches,
        s.vacant_branches,
        s.loops,
        s.joints,
        s.joints_per_branch,
        s.extra_joints,
    )


def test_worked_example_of_section_3_2():
    s = synthesize(6, 6, quadrilaterals=1, hexagons=2)
    assert (s.platforms, s.platform_joints) == (3, 16)
    assert numbers(s) == (5, 11, 6, 8, 48, 4, 4)
    # "5 joints on four branches and 4 joints on the remaining seven branches"
    assert sorted(s.branch_joints()) == [4] * 7 + [5] * 4
    assert sum(s.branch_joints()) == s.joints


def test_thesis_manipulator_structure():
    # Section 4.1: "class 1, type 6, kind 0, order 6": one hexagonal platform, six legs.
    s = synthesize(6, 6, hexagons=1)
    assert s.classification == "class 1, type 6, kind 0, order 6"
    assert s.branches == 6 and s.loops == 5
    # Five passive joints per U-P-S leg (2 + 1 + 3 = 6 minus the actuated one).
    assert s.branch_joints() == (5,) * 6


def test_thesis_manipulator_mobility():
    legs = len(ACTUATOR_NAMES)
    freedoms = [2, 1, 3] * legs  # U, P, S joints of every leg
    loops = independent_loops(platform_joints=legs, connections=0, platforms=1)
    # Independent route: Euler's L = 1 + j - l over the joints (3 per leg) and links
    # (base, platform, cylinder and rod of each leg), then Kutzbach's formula.
    joints, links = 3 * legs, 2 + 2 * legs
    assert loops == 1 + joints - links
    w = mobility(6, freedoms, loops)
    assert w == 6 * (links - 1 - joints) + sum(freedoms) == legs
    # The same in single-mobility joints, and from the kinematic model: with all six
    # actuators locked the constraint Jacobians are of full rank, so 6 inputs fix the pose.
    assert mobility(6, sum(freedoms), loops) == w
    jx, jq = constraint_jacobians(DEFAULT, DEFAULT.reset_pose + [50, -30, 100, 0.1, -0.05, 0.2])
    assert np.linalg.matrix_rank(jx) == w and np.linalg.matrix_rank(np.diag(jq)) == w


def test_mobility_redundant_connections_and_single_loop():
    # Eq. (3.2): q redundant connections add to W; a lone 4R loop in the plane has 1 DOF.
    assert mobility(3, 4, independent_loops(0, 0, 0)) == 1
    assert mobility(6, 4, 1, redundant=3) == 1  # Bennett linkage: 4 - 6 + 3
    with pytest.raises(ValueError, match="joints\\[1\\]"):
        mobility(6, [1, 0], 1)
    with pytest.raises(ValueError, match="negative"):
        independent_loops(3, 5, 1)


@pytest.mark.parametrize(
    "lam, dof, counts, condition",
    [
        (3, 6, (0, 0, 0, 1), "condition 1"),  # a hexagon needs lambda >= 6
        (5, 4, (0, 0, 0, 2), "condition 1"),
        (6, 12, (0, 0, 0, 2), "condition 2"),  # C = 0: the two platforms are not joined
        (6, 11, (1, 0, 0, 0), "condition 2"),  # C = -4 (and 7 holds)
        (6, 0, (0, 0, 0, 1), "condition 2"),  # W = 0: no vacant branches
        (6, 5, (0, 1, 0, 2), "condition 7"),  # N = 16, W = 5: C = 5.5
    ],
)
def test_each_condition_rejects(lam, dof, counts, condition):
    expected = reference_failures(lam, dof, counts)
    assert condition in expected
    with pytest.raises(ValueError, match=condition) as info:
        synthesize(lam, dof, *counts)
    assert str(info.value).count("fails") == len(expected)


def test_condition_1_lower_bound_and_branch_limit_through_violations():
    # Unreachable from platform shapes (each has >= 3 joints, and conditions 1 and 2 imply
    # the branch limit), so checked on raw counts B, N.
    assert any("condition 1" in m for m in violations(6, 4, platforms=2, platform_joints=5))
    msgs = violations(6, 2, platforms=1, platform_joints=100)  # C = 49, b = 51, j = 294
    assert any("at most 5 joints" in m and "puts 6" in m for m in msgs)
    assert violations(6, 6, platforms=3, platform_joints=16) == ()


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(lambda_=7, dof=6, hexagons=1), "lambda_"),
        (dict(lambda_=6.0, dof=6, hexagons=1), "lambda_"),
        (dict(lambda_=6, dof=-1, hexagons=1), "dof"),
        (dict(lambda_=6, dof=6, pentagons=-2), "pentagons"),
        (dict(lambda_=6, dof=6, triangles=True), "triangles"),
        (dict(lambda_=6, dof=6), "at least one platform"),
        (dict(lambda_=6, dof=6, hexagons=10**11), "hexagons must be from 0 to 1000"),
        (dict(lambda_=6, dof=10**20, hexagons=3), "dof must be from 0 to 6000"),
        (dict(lambda_=6, dof=6, hexagons=600, pentagons=600), "at most 1000 platforms"),
    ],
)
def test_bad_input_names_the_problem(kwargs, name):
    with pytest.raises(ValueError, match=name):
        synthesize(**kwargs)


@settings(max_examples=300, deadline=None)
@given(
    st.integers(2, 6),
    st.integers(0, 10),
    st.tuples(*[st.integers(0, 4)] * 4).filter(any),
)
def test_synthesize_matches_the_thesis_conditions(lam, dof, counts):
    failed = reference_failures(lam, dof, counts)
    if failed:
        with pytest.raises(ValueError) as info:
            synthesize(lam, dof, *counts)
        assert all(name in str(info.value) for name in failed)
        assert str(info.value).count("fails") == len(failed)
        return
    s = synthesize(lam, dof, *counts)
    assert numbers(s) == reference_numbers(lam, dof, counts)
    # Eq. (3.9) item 2 note, (3.5), (3.8), (3.4); one actuator per vacant branch gives W.
    assert s.branches == s.connections + s.vacant_branches and s.vacant_branches == dof
    assert s.links == (lam - 1) * s.loops and s.joints == s.loops + s.links
    assert mobility(lam, s.joints, s.loops) == 0
    assert mobility(lam, s.joints + s.vacant_branches, s.loops) == dof
    assert max(s.branch_joints()) <= 5 and len(s.branch_joints()) == s.branches


@pytest.mark.parametrize("lam, dof, bound", [(6, 6, 6), (6, 3, 5), (5, 5, 5), (3, 3, 8), (4, 2, 4)])
def test_enumeration_is_exactly_the_valid_set(lam, dof, bound):
    brute = {
        counts: reference_numbers(lam, dof, counts)
        for counts in itertools.product(range(bound + 1), repeat=4)
        if 1 <= sum(counts) <= bound and not reference_failures(lam, dof, counts)
    }
    found = enumerate_structures(lam, dof, bound)
    assert {s.shape_counts: numbers(s) for s in found} == brute
    assert len(found) == len(brute)  # no duplicates
    assert [s.platforms for s in found] == sorted(s.platforms for s in found)
    for s in found[:: max(1, len(found) // 10)]:
        assert s == synthesize(lam, dof, *s.shape_counts)


def test_enumeration_contains_the_worked_example_and_rejects_bad_bounds():
    assert synthesize(6, 6, 0, 1, 0, 2) in enumerate_structures(6, 6, 3)
    assert enumerate_structures(2, 2, 4) == []  # 3B <= N <= 2B is impossible
    for bound in (0, 31):
        with pytest.raises(ValueError, match="max_platforms"):
            enumerate_structures(6, 6, bound)


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_json(capsys):
    argv = "synth --lambda 6 --dof 6 --quadrilaterals 1 --hexagons 2 --json".split()
    code, out, err = run(capsys, *argv)
    assert code == 0 and err == ""
    got = json.loads(out)
    expected = dict(
        connections=5,
        branches=11,
        vacant_branches=6,
        loops=8,
        joints=48,
        joints_per_branch=4,
        extra_joints=4,
    )
    assert {k: got[k] for k in expected} == expected


def test_cli_text(capsys):
    code, out, _ = run(capsys, "synth", "--lambda", "6", "--dof", "6", "--hexagons", "1")
    assert code == 0
    assert "class 1, type 6, kind 0, order 6" in out and "L = 5" in out


def test_cli_enumerate_json(capsys):
    code, out, _ = run(capsys, "synth", "--lambda", "6", "--dof", "6", "--enumerate", "3", "--json")
    assert code == 0
    listed = json.loads(out)
    expected = enumerate_structures(6, 6, 3)
    assert len(listed) == len(expected) > 0
    assert [tuple(d[k] for k in SHAPES) for d in listed] == [s.shape_counts for s in expected]
    assert {"quadrilaterals": 1, "hexagons": 2, "connections": 5}.items() <= next(
        d for d in listed if (d["quadrilaterals"], d["hexagons"], d["triangles"]) == (1, 2, 0)
    ).items()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--lambda", "6", "--dof", "5", "--hexagons", "1"], "condition 7"),
        (["--lambda", "3", "--dof", "3", "--hexagons", "1"], "condition 1"),
        (["--lambda", "6", "--dof", "6"], "at least one platform"),
        (["--lambda", "six", "--dof", "6"], "--lambda"),
        (["--lambda", "6", "--dof", "6", "--triangles", "-1"], "triangles"),
        (["--lambda", "6", "--dof", "6", "--enumerate", "3", "--hexagons", "1"], "--hexagons"),
        (["--lambda", "6", "--dof", "6", "--enumerate", "0"], "max_platforms"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(capsys, argv, words):
    code, out, err = run(capsys, "synth", *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and words in err
