"""Structural synthesis of parallel manipulators (thesis chapter 3, the CASSoM program).

From the DOF of the workspace lambda, the DOF of the mechanism W and the platforms used
(triangles, quadrilaterals, pentagons, hexagons: 3, 4, 5, 6 joints each) follow the
structural numbers of eq. (3.1) and (3.7)-(3.9):

- B platforms holding N joints, b_v = W vacant branches (one actuator each),
- C = (N - b_v) / 2 connections between platforms, b = N - C branches,
- L = N - C - B independent loops, j = lambda L joints and n = (lambda - 1) L links of the
  structural group, j_b = j div b joints per branch with j mod b branches taking one extra,

subject to 3B <= N <= lambda B (condition 1), B - 1 <= C <= N/2 - 1 (condition 2), C whole
(condition 7, b_v = N - 2C) and at most five joints on a branch.  The branch limit
follows from conditions 1 and 2 (b = N - C <= N - B + 1 <= (lambda - 1) B + 1, so
j = lambda (b - B) <= 5b), but it is checked on its own as the thesis states it.  "Joint"
means a single-mobility kinematic pair throughout, as in the thesis.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

#: Joints on each platform shape, in the order triangle, quadrilateral, pentagon, hexagon.
PLATFORM_JOINTS = (3, 4, 5, 6)
PLATFORM_SHAPES = ("triangles", "quadrilaterals", "pentagons", "hexagons")
#: A branch of a structural group holds at most this many joints (section 3.2).
MAX_BRANCH_JOINTS = 5
#: Values of lambda (independent loop-closure equations) the thesis uses.
LAMBDA_RANGE = (2, 6)
#: Largest platform count ``enumerate_structures`` accepts (the list grows as its 4th power).
MAX_ENUMERATED_PLATFORMS = 30
#: Most platforms of one structure, and the largest DOF W (a valid W is at most N - 2B + 2,
#: below six joints per platform): far beyond any mechanism, and numbers that stay small.
MAX_PLATFORMS = 1000
MAX_DOF = PLATFORM_JOINTS[-1] * MAX_PLATFORMS


@dataclass(frozen=True)
class Structure:
    """Structural numbers of a parallel manipulator (eq. 3.1, 3.7-3.9).

    The inputs (``lambda_``, ``dof`` and the platform counts) come first, then
    ``platforms`` B, ``platform_joints`` N and the results.
    """

    lambda_: int
    dof: int
    triangles: int
    quadrilaterals: int
    pentagons: int
    hexagons: int
    platforms: int
    platform_joints: int
    connections: int
    branches: int
    vacant_branches: int
    loops: int
    joints: int
    links: int
    joints_per_branch: int
    extra_joints: int

    def branch_joints(self) -> tuple[int, ...]:
        """Joints on each of the b branches, the ones taking an extra joint first."""
        jb, extra = self.joints_per_branch, self.extra_joints
        return (jb + 1,) * extra + (jb,) * (self.branches - extra)

    @property
    def classification(self) -> str:
        """Class (platforms), type (platform shapes), kind (connections), order (vacant
        branches) in the thesis's words, e.g. ``"class 1, type 6, kind 0, order 6"``."""
        shapes = [
            str(k)
            for k, m in zip(PLATFORM_JOINTS, self.shape_counts, strict=True)
            for _ in range(m)
        ]
        return (
            f"class {self.platforms}, type {'-'.join(shapes)}, "
            f"kind {self.connections}, order {self.vacant_branches}"
        )

    @property
    def shape_counts(self) -> tuple[int, int, int, int]:
        """(triangles, quadrilaterals, pentagons, hexagons)."""
        return (self.triangles, self.quadrilaterals, self.pentagons, self.hexagons)

    def as_dict(self) -> dict:
        """Plain dictionary (JSON-ready); ``lambda_`` is spelled ``lambda``."""
        out = asdict(self)
        return {"lambda": out.pop("lambda_"), **out}


def _integer(name: str, value, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < low or (high is not None and value > high):
        bound = f"from {low} to {high}" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be {bound}, got {value}")
    return int(value)


def _check_lambda(lambda_) -> int:
    return _integer("lambda_ (DOF of the workspace)", lambda_, *LAMBDA_RANGE)


def _numbers(lambda_: int, dof: int, platforms, platform_joints) -> dict[str, np.ndarray]:
    """Structural numbers (arrays over candidates), with C rounded down when not whole."""
    B = np.asarray(platforms)
    N = np.asarray(platform_joints)
    C = (N - dof) // 2
    b = N - C
    L = N - C - B  # eq. (3.1)
    j = lambda_ * L  # eq. (3.7)
    jb, extra = np.divmod(j, np.maximum(b, 1))
    return {
        "twice_connections": N - dof,
        "connections": C,
        "branches": b,
        "vacant_branches": N - 2 * C,
        "loops": L,
        "joints": j,
        "links": (lambda_ - 1) * L,  # eq. (3.8)
        "joints_per_branch": jb,
        "extra_joints": extra,
    }


def _conditions(lambda_: int, platforms, platform_joints, nums: dict) -> dict[str, np.ndarray]:
    """Which candidates satisfy each condition (boolean arrays)."""
    B = np.asarray(platforms)
    N = np.asarray(platform_joints)
    twice_c = nums["twice_connections"]
    whole = twice_c % 2 == 0
    return {
        "1": (3 * B <= N) & (N <= lambda_ * B),
        # Doubled so that it also reads correctly when C is not whole.
        "2": (2 * (B - 1) <= twice_c) & (twice_c <= N - 2),
        "7": whole,
        # Only meaningful for a whole C; a failing condition 7 is reported instead.
        "branch": ~whole | (nums["joints"] <= MAX_BRANCH_JOINTS * nums["branches"]),
    }


def violations(lambda_: int, dof: int, platforms: int, platform_joints: int) -> tuple[str, ...]:
    """Messages of every condition of eq. (3.9) the specification breaks (empty if valid).

    Parameters
    ----------
    lambda_ : DOF of the workspace (6 spatial, 3 planar or spherical).
    dof : DOF W of the mechanism, the number of vacant branches b_v.
    platforms : number of platforms B.
    platform_joints : total number of joints N on the platforms.
    """
    lambda_ = _check_lambda(lambda_)
    dof = _integer("dof", dof, 0, MAX_DOF)
    B = _integer("platforms", platforms, 1, MAX_PLATFORMS)
    N = _integer("platform_joints", platform_joints, 0, PLATFORM_JOINTS[-1] * MAX_PLATFORMS)
    nums = _numbers(lambda_, dof, B, N)
    ok = _conditions(lambda_, B, N, nums)
    c = nums["twice_connections"] / 2
    c_text = f"{c:g}"
    out = []
    if not ok["1"]:
        out.append(
            f"condition 1 (3B <= N <= lambda B) fails: N = {N} platform joints on B = {B} "
            f"platforms with lambda = {lambda_} must lie in [{3 * B}, {lambda_ * B}]"
        )
    if not ok["2"]:
        why = (
            "fewer connections than needed to join the platforms"
            if c < B - 1
            else "W must be at least 2: a structure needs two vacant branches"
        )
        out.append(
            f"condition 2 (B - 1 <= C <= N/2 - 1) fails: C = (N - W)/2 = {c_text} "
            f"must lie in [{B - 1}, {N / 2 - 1:g}] ({why})"
        )
    if not ok["7"]:
        out.append(
            f"condition 7 (b_v = N - 2C) fails: C = (N - W)/2 = ({N} - {dof})/2 is not whole; "
            "N and W must be both even or both odd"
        )
    if not ok["branch"]:
        j, b = int(nums["joints"]), int(nums["branches"])
        most = int(nums["joints_per_branch"]) + (int(nums["extra_joints"]) > 0)
        out.append(
            f"branch limit (at most {MAX_BRANCH_JOINTS} joints on a branch) fails: j = {j} "
            f"joints on b = {b} branches puts {most} on some branch"
        )
    return tuple(out)


def synthesize(
    lambda_: int,
    dof: int,
    triangles: int = 0,
    quadrilaterals: int = 0,
    pentagons: int = 0,
    hexagons: int = 0,
) -> Structure:
    """Structural numbers of a parallel manipulator from its platforms (CASSoM).

    Parameters
    ----------
    lambda_ : DOF of the workspace, 2..6 (6 spatial, 3 planar or spherical).
    dof : DOF W of the mechanism, 0..``MAX_DOF``; there are b_v = W vacant branches for the
        actuators.
    triangles, quadrilaterals, pentagons, hexagons : platforms with 3, 4, 5, 6 joints, at
        most ``MAX_PLATFORMS`` in all.

    Raises
    ------
    ValueError
        On bad input, or naming every condition of eq. (3.9) (and the five-joint branch
        limit) that the specification breaks.
    """
    counts = tuple(
        _integer(name, value, 0, MAX_PLATFORMS)
        for name, value in zip(
            PLATFORM_SHAPES, (triangles, quadrilaterals, pentagons, hexagons), strict=True
        )
    )
    B = sum(counts)
    if B == 0:
        raise ValueError("at least one platform is needed (all platform counts are 0)")
    if B > MAX_PLATFORMS:
        raise ValueError(f"at most {MAX_PLATFORMS} platforms in all, got {B}")
    N = int(np.dot(counts, PLATFORM_JOINTS))
    problems = violations(lambda_, dof, B, N)
    if problems:
        raise ValueError("invalid platform specification: " + "; ".join(problems))
    return _structure(lambda_, dof, counts, B, N, _numbers(lambda_, dof, B, N))


def _structure(lambda_: int, dof: int, counts, B: int, N: int, nums: dict) -> Structure:
    fields = {k: int(v) for k, v in nums.items() if k != "twice_connections"}
    shapes = {name: int(m) for name, m in zip(PLATFORM_SHAPES, counts, strict=True)}
    return Structure(
        lambda_=int(lambda_),
        dof=int(dof),
        **shapes,
        platforms=int(B),
        platform_joints=int(N),
        **fields,
    )


def _shape_counts(platforms: int) -> np.ndarray:
    """Every (triangles, quadrilaterals, pentagons, hexagons) summing to ``platforms``, (K, 4)."""
    t, q, p = np.indices((platforms + 1,) * 3).reshape(3, -1)
    keep = t + q + p <= platforms
    t, q, p = t[keep], q[keep], p[keep]
    return np.stack([t, q, p, platforms - t - q - p], axis=1)


def enumerate_structures(lambda_: int, dof: int, max_platforms: int) -> list[Structure]:
    """Every platform combination of 1..``max_platforms`` platforms meeting all conditions.

    Parameters
    ----------
    lambda_ : DOF of the workspace, 2..6.
    dof : DOF W of the mechanism.
    max_platforms : largest number of platforms B, 1..``MAX_ENUMERATED_PLATFORMS``.

    Returns
    -------
    Structures ordered by B, then by the counts (triangles, quadrilaterals, pentagons,
    hexagons) in ascending order.
    """
    lambda_ = _check_lambda(lambda_)
    dof = _integer("dof", dof, 0, MAX_DOF)
    max_platforms = _integer("max_platforms", max_platforms, 1, MAX_ENUMERATED_PLATFORMS)
    out = []
    for B in range(1, max_platforms + 1):
        counts = _shape_counts(B)
        N = counts @ np.array(PLATFORM_JOINTS)
        nums = _numbers(lambda_, dof, B, N)
        valid = np.logical_and.reduce(list(_conditions(lambda_, B, N, nums).values()))
        for i in np.flatnonzero(valid):
            row = {k: v[i] for k, v in nums.items()}
            out.append(_structure(lambda_, dof, counts[i], B, N[i], row))
    return out


def independent_loops(platform_joints: int, connections: int, platforms: int) -> int:
    """Independent closed loops L = N - C - B (eq. 3.1); a single loop when B = 0.

    Parameters
    ----------
    platform_joints : joints N on the platforms.
    connections : intermediate branches C between platforms.
    platforms : platforms B.
    """
    N = _integer("platform_joints", platform_joints, 0)
    C = _integer("connections", connections, 0)
    B = _integer("platforms", platforms, 0)
    if B == 0:
        if N or C:
            raise ValueError("without platforms there are no platform joints or connections")
        return 1
    loops = N - C - B
    if loops < 0:
        raise ValueError(f"N - C - B = {N} - {C} - {B} is negative: not a closed chain")
    return loops


def mobility(lambda_: int, joints: int | Sequence[int], loops: int, redundant: int = 0) -> int:
    """DOF W of a mechanism by the structural formula (eq. 3.2/3.3).

    W = sum f_i - lambda L + q.

    Parameters
    ----------
    lambda_ : independent scalar loop-closure equations per loop, 2..6.
    joints : number of single-mobility joints, or the mobility f_i of each joint
        (e.g. 2 for a universal joint, 3 for a spherical joint).
    loops : independent loops L (see ``independent_loops``).
    redundant : redundant connections q.
    """
    lambda_ = _check_lambda(lambda_)
    if isinstance(joints, Sequence):
        freedoms = sum(_integer(f"joints[{i}]", f, 1) for i, f in enumerate(joints))
    else:
        freedoms = _integer("joints", joints, 0)
    L = _integer("loops", loops, 0)
    q = _integer("redundant", redundant, 0)
    return freedoms - lambda_ * L + q
