"""The pose-group proofs (reachability, conditioning) against the core functions pose by
pose: whatever a group proof claims holds at every pose of the group."""

from __future__ import annotations

import numpy as np
import pytest
from support import perturbed

from hybridpm.analysis.interference import closest_parameters, reciprocal
from hybridpm.analysis.reachable import reachable_mask
from hybridpm.kinematics.jacobian import conditioning
from hybridpm.optimize import load_task
from hybridpm.optimize.batch import group_proofs, prepare
from hybridpm.optimize.designs import DesignArrays
from hybridpm.optimize.proofs import _closest

#: A circle near the pistons' upper limit and tilts in a box: groups with room to spare,
#: groups close to a limit and groups beyond it.
TASK = {
    "trajectory": "circle:400:2",
    "home": [0, 0, 2600, 0, 0, 0],
    "samples": 640,
    "workspace": {"center": [0, 0, 2300], "size": 500, "points": 3, "tilt": 20},
    "requirements": {"min_conditioning": 0.3},
    "variables": {"inner_radius": [400, 1500], "outer_radius": [700, 2400]},
    "fixed": {"stroke": 1900},
    "objectives": ["footprint"],
}


#: Single poses first: the groups the proofs try are not the first ones.
SINGLES_FIRST = {**TASK, "poses": [[0, 0, 2300, 0, 0, 0], [300, -200, 2100, 10, -5, 20]]}


@pytest.mark.parametrize("spec", [TASK, SINGLES_FIRST], ids=["grouped-first", "singles-first"])
@pytest.mark.parametrize("kind", ["thesis", "perturbed"])
def test_what_a_group_proves_holds_at_every_pose_of_the_group(kind, spec):
    task = load_task(spec)
    rng = np.random.default_rng(8)
    designs = []
    for x in rng.uniform(*task.bounds, (30, 2)):
        try:
            designs.append(task.design(x))
        except ValueError:
            continue
    if kind == "perturbed":
        designs = [perturbed(d, seed) for seed, d in enumerate(designs)]
    prepared = prepare(task, ["footprint"])
    required = task.requirements.min_conditioning
    reach, near = group_proofs(
        DesignArrays.of_designs(designs, task.requirements), prepared, required
    )
    counts = {"reach": [0, 0], "near": [0, 0]}
    for i, design in enumerate(designs):
        ok = reachable_mask(task.requirements.checked_design(design), task.poses)
        k = conditioning(design, task.poses)[0]
        for g in range(reach.shape[1]):
            rows = prepared.groups.of_pose == g
            if reach[i, g]:
                assert ok[rows].all(), (i, g)
            if near[i, g]:
                assert np.all(k[rows] >= required), (i, g)
            if prepared.groups.tried[g]:
                counts["reach"][int(reach[i, g])] += 1
                counts["near"][int(near[i, g])] += 1
                counts.setdefault("reachable", [0, 0])[int(ok[rows].all())] += 1
            else:  # single poses are left to the pose-by-pose checks
                assert not reach[i, g] and not near[i, g]
    # Both outcomes occur, and most truly reachable groups are proved.
    assert min(counts["reach"]) > 0 and min(counts["near"]) > 0
    assert counts["reach"][1] >= 0.5 * counts["reachable"][1]


def test_compiled_closest_points_equal_the_core():
    # The compiled proofs' closest points of two segments, against the core's numpy
    # version; parallel segments and a segment of zero length included.
    rng = np.random.default_rng(4)
    d1, d2, r = rng.standard_normal((3, 200, 3))
    d2[0] = 2.5 * d1[0]
    d1[1] = 0.0
    b, c, f = (np.sum(u * w, axis=1) for u, w in ((d1, d2), (d1, r), (d2, r)))
    a, e = np.sum(d1 * d1, axis=1), np.sum(d2 * d2, axis=1)
    expected = closest_parameters(b, c, f, a, e, reciprocal(a), reciprocal(e))
    got = np.array([_closest(*args) for args in zip(b, c, f, a, e, strict=True)]).T
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
