"""Batch evaluation: many designs against every task pose at once.

The population of a search shares the task's poses, so the per-pose work (rotations, the
pose groups of :mod:`.proofs`, the twists and the parts of the platform wrench that do not
depend on the design) is done once per task (:func:`prepare`), and the designs come as
arrays (:mod:`.designs`), not as ``Design`` objects.  The (design, pose) pairs are then
evaluated pose chunk after pose chunk:

- reachability, on the leg vectors of every pair as the core's lean reachability computes
  them: proved for whole groups of poses where the group's centre has room to spare
  (:mod:`.proofs`), pose by pose with the core's lean checks elsewhere;
- the Jacobian measures (the compiled per-pair kernels of :mod:`.jacobians`) only for the
  designs reachable at every pose so far: a design that misses a pose is infeasible whatever its measures, and only its share
  of unreachable poses (its violation) is computed further.

Every value equals the core function's to rounding (the tests compare them on perturbed
machines); the search re-checks the designs it returns with the core functions anyway.

Over 400 lines: the chunked evaluation is one pipeline (reachability, group proofs,
measures and their summaries) whose steps share the evaluation's arrays; split, every step
would pass a dozen of them on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.interference import PAIR_FIRST, PAIR_SECOND, pair_gaps_of
from ..analysis.reachable import angles_ok, lengths_ok
from ..model.design import Design
from ..model.legs import ACTUATOR_LEGS
from ..model.pose import rotation_matrix
from ..model.units import length_scale
from .algebra import exact_conditioning
from .check import REQUIREMENTS
from .designs import DesignArrays, task_designs
from .jacobians import Pairs
from .proofs import GROUP, PoseGroups, proved_groups

#: Measures the batch evaluation computes (objectives name them as ``fast``).
MEASURES = (
    "footprint",
    "conditioning",
    "peak_torque",
    "peak_force",
    "position_error",
    "orientation_error",
    "stiffness",
)
#: (design, pose) pairs per chunk of the pose-by-pose reachability checks (numpy).
CHUNK = 16384
#: Most (design, pose) pairs evaluated in one go (the per-pair arrays of the verdicts and
#: of the proxies of the exact minimum).
MAX_PAIRS = 1 << 18
#: Poses per design whose conditioning is computed exactly before the certificates.
CANDIDATES = 4
#: Most poses per design computed exactly when the certificates leave more open; beyond
#: it the value is the minimum over the ones computed (an upper bound of the true one).
MAX_EXACT = 64
_S = length_scale("mm")  # metres per mm


@dataclass(frozen=True)
class Prepared:
    """The per-pose data of a task, computed once (:func:`prepare`) and shared by batches.

    ``rotation`` (3, 3, N) and ``position`` (3, N) hold R and t entry by entry; ``force``
    (3, N) is s f of the platform wrench (s metres per mm), ``moment0`` + r^2
    ``moment_r2`` (3, N) its moment for an outer platform radius r (m).
    """

    task: object
    # What the task needs: "conditioning", "efforts", "speeds", "accuracy", "stiffness".
    needs: frozenset
    rotation: np.ndarray
    position: np.ndarray
    groups: PoseGroups
    twists: np.ndarray | None = None  # (N, 6) SI
    twist_rates: np.ndarray | None = None  # (N, 6) SI
    force: np.ndarray | None = None
    moment0: np.ndarray | None = None
    moment_r2: np.ndarray | None = None


@dataclass
class BatchResult:
    """Per-design outcomes of :func:`evaluate_batch` (D designs).

    Attributes
    ----------
    violations : array (D, len(REQUIREMENTS))
        How far each requirement is missed, as in :meth:`DesignCheck.violations`.
    measures : dict
        Measure name -> (values (D,), pose index (D,), -1 for none); NaN for designs that
        fail reachability (their measures are not computed).
    first_unreachable : array (D,)
        Index of the first unreachable task pose, -1 when all are reachable.
    """

    violations: np.ndarray
    measures: dict
    first_unreachable: np.ndarray

    @classmethod
    def empty(cls, count: int, measures) -> BatchResult:
        return cls(
            violations=np.zeros((count, len(REQUIREMENTS))),
            measures={m: (np.full(count, np.nan), np.full(count, -1)) for m in measures},
            first_unreachable=np.full(count, -1),
        )


def prepare(task, measures) -> Prepared:
    """The per-pose data of ``task`` for the batch measures ``measures`` it needs."""
    req = task.requirements
    needs = set()
    if "conditioning" in measures or req.min_conditioning > 0:
        needs.add("conditioning")
    if {"peak_torque", "peak_force"} & set(measures) or req.efforts_rated:
        needs.add("efforts")
    if req.speeds_rated:
        needs.add("speeds")
    if {"position_error", "orientation_error"} & set(measures):
        needs.add("accuracy")
    if "stiffness" in measures or req.min_stiffness > 0:
        needs.add("stiffness")
    poses = task.poses
    R = rotation_matrix(poses)
    motion = _motion_data(task, R) if needs & {"efforts", "speeds"} else {}
    return Prepared(
        task,
        frozenset(needs),
        np.ascontiguousarray(R.transpose(1, 2, 0)),
        np.ascontiguousarray(poses[:, :3].T),
        PoseGroups.of(R, poses[:, :3]),
        **motion,
    )


#: The six independent entries (i, j) of a symmetric 3 x 3 tensor.
_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _motion_data(task, R: np.ndarray) -> dict:
    """Twists and the design-independent parts of the Newton-Euler wrench (SI).

    The moment I alpha + omega x I omega of the platform is linear in its inertia tensor I
    (platform frame), the one part that depends on the design: I = A + B r^2 for an outer
    platform radius r (``Load.inertia_model``), so the moment is the moment of A plus r^2
    that of B.  Mass and centre of mass of platform and payload do not depend on the
    design (the plate is centred on the platform origin).
    """
    n = len(task.poses)
    twists, rates = np.zeros((n, 6)), np.zeros((n, 6))
    for motion in task.motions:
        rows = slice(motion.start, motion.start + len(motion.trajectory))
        twists[rows] = motion.trajectory.twists
        rates[rows] = motion.trajectory.twist_rates
    twists[:, :3] *= _S
    rates[:, :3] *= _S
    # Mass and centre of mass do not depend on the design: any design gives them.
    body = task.load.massprops(Design(1.0, 2.0)).moving
    c = R @ body.com
    w, alpha = twists[:, 3:], rates[:, 3:]
    a_com = rates[:, :3] + np.cross(alpha, c) + np.cross(w, np.cross(w, c))
    force = body.mass * (a_com - np.asarray(task.load.gravity))
    moments = np.empty((6, n, 3))
    for k, (i, j) in enumerate(_SYM):
        E = np.zeros((3, 3))
        E[i, j] = E[j, i] = 1.0
        ER = R @ E @ np.swapaxes(R, 1, 2)
        moments[k] = np.einsum("nij,nj->ni", ER, alpha)
        moments[k] += np.cross(w, np.einsum("nij,nj->ni", ER, w))
    base, slope = (np.array([m[i, j] for i, j in _SYM]) for m in task.load.inertia_model())
    moment0 = np.cross(c, force) + np.einsum("k,knc->nc", base, moments)
    return dict(
        twists=twists,
        twist_rates=rates,
        force=np.ascontiguousarray((_S * force).T),
        moment0=np.ascontiguousarray(moment0.T),
        moment_r2=np.ascontiguousarray(np.einsum("k,knc->cn", slope, moments)),
    )


# -- the evaluation -------------------------------------------------------------------


def evaluate_batch(designs: list[Design], prepared: Prepared, measures=()) -> BatchResult:
    """Requirements and ``measures`` (names of :data:`MEASURES`) of ``designs``.

    A design that misses reachability is not evaluated further (its measures are NaN):
    it is infeasible whatever they are.
    """
    arrays = DesignArrays.of_designs(designs, prepared.task.requirements)
    return evaluate_arrays(arrays, prepared, measures)


def evaluate_vectors(X: np.ndarray, prepared: Prepared, measures=()):
    """:func:`evaluate_batch` of the task's designs of variable vectors X (n, n_var),
    without building ``Design`` objects: (valid (n,), result of the valid ones or None)."""
    valid, arrays = task_designs(prepared.task, X)
    if arrays is None:
        return valid, None
    return valid, evaluate_arrays(arrays, prepared, measures)


def evaluate_arrays(arrays: DesignArrays, prepared: Prepared, measures=()) -> BatchResult:
    """:func:`evaluate_batch` of designs given as :class:`DesignArrays`."""
    unknown = [m for m in measures if m not in MEASURES]
    if unknown:
        raise ValueError(f"unknown measure {unknown[0]!r}; use one of {', '.join(MEASURES)}")
    count, n = len(arrays), len(prepared.task.poses)
    result = BatchResult.empty(count, measures)
    if "footprint" in measures:
        result.measures["footprint"][0][:] = arrays.footprint
    group = max(1, MAX_PAIRS // n)
    with np.errstate(all="ignore"):
        for start in range(0, count, group):
            rows = np.arange(start, min(start + group, count))
            _Evaluation(_subset(arrays, rows), prepared, measures).run(result, rows)
    return result


def _subset(arrays: DesignArrays, rows: np.ndarray) -> DesignArrays:
    if len(rows) == len(arrays):
        return arrays
    return DesignArrays(
        base=arrays.base[rows],
        platform=arrays.platform[rows],
        tangents=arrays.tangents[rows],
        normals=arrays.normals[rows],
        length=arrays.length[rows],
        limits=arrays.limits.take(rows, stacked=True),
        flat=arrays.flat,
        planar=arrays.planar,
    )


class _Evaluation:
    """One pass over the task's poses for D designs (see the module docstring)."""

    def __init__(self, arrays: DesignArrays, prepared: Prepared, measures):
        self.arrays, self.prepared, self.measures = arrays, prepared, measures
        self.leg_base = _columns(arrays.base)
        self.leg_platform = _columns(arrays.platform)
        self.pairs = Pairs(arrays, prepared)

    def run(self, result: BatchResult, rows: np.ndarray) -> None:
        prepared = self.prepared
        count, n = len(self.arrays), len(prepared.task.poses)
        step = max(GROUP, CHUNK // count)
        reach = np.empty((count, n), dtype=bool)
        alive = np.ones(count, dtype=bool)
        wanted = prepared.needs or set(self.measures) - {"footprint"}
        measures = _Measures(count, n, prepared, self.measures, self.pairs) if wanted else None
        proved = self._proofs(measures)
        for start in range(0, n, step):
            sl = slice(start, min(start + step, n))
            groups = prepared.groups.of_pose[sl]
            ok = self._reachable(sl, proved[:, groups])
            reach[:, sl] = ok
            alive &= ok.all(axis=1)
            if measures is not None and alive.any():
                measures.add(np.flatnonzero(alive), sl, groups)
        bad = ~reach
        result.violations[rows, 0] = bad.mean(axis=1)
        result.first_unreachable[rows] = np.where(bad.any(axis=1), bad.argmax(axis=1), -1)
        if measures is not None and alive.any():
            measures.finish(result, rows, np.flatnonzero(alive))

    def _proofs(self, measures) -> np.ndarray:
        """(D, G) reachability proved for whole pose groups; also, when only a required
        minimum matters, the groups whose conditioning is proved (kept in ``measures``)."""
        required = None if measures is None or measures.certified is None else measures.required
        proved, near = prove_groups(self, required)
        if near is not None:
            measures.certified = near
        return proved

    def _core_legs(self, di: np.ndarray, poses: np.ndarray) -> tuple:
        """Leg components (6, K), leg order, of pairs (design di, pose), computed exactly as
        :func:`hybridpm.analysis.interference.leg_components_from` does (so the lean
        checks on them give the core's verdicts bit for bit)."""
        R, t = self.prepared.rotation[:, :, poses], self.prepared.position[:, poses]
        px, py, pz = (c[:, di, 0] for c in self.leg_platform)
        out = []
        for k in range(3):
            comp = px * R[k, 0] + py * R[k, 1]
            if not self.arrays.flat:
                comp = comp + pz * R[k, 2]
            out.append((comp - self.leg_base[k][:, di, 0]) + t[k])
        return tuple(out)

    def _reachable(self, sl: slice, proved: np.ndarray) -> np.ndarray:
        """(D, n) verdicts of :func:`hybridpm.analysis.reachable.reachable_mask` at the
        poses ``sl``, given the pairs ``proved`` (D, n) reachable by their groups.  The
        other pairs are checked as the core checks them: leg lengths, then the joint
        angles where the lengths fit, then interference where the joints do."""
        ok = proved.copy()
        idx = np.flatnonzero(~proved)
        if idx.size == 0:
            return ok
        di, ni = np.divmod(idx, proved.shape[1])
        comps = self._core_legs(di, ni + sl.start)
        l2 = comps[0] * comps[0] + comps[1] * comps[1] + comps[2] * comps[2]
        lim = self.arrays.limits
        keep = np.flatnonzero(lengths_ok(lim.take(di), l2))
        comps, l2, di, ni, idx = (
            tuple(c[:, keep] for c in comps),
            l2[:, keep],
            di[keep],
            ni[keep],
            idx[keep],
        )
        normal = tuple(self.prepared.rotation[k, 2, sl][ni] for k in range(3))
        keep = np.flatnonzero(angles_ok(lim.take(di), *comps, l2, normal))
        comps, l2, di, idx = tuple(c[:, keep] for c in comps), l2[:, keep], di[keep], idx[keep]
        contact2 = lim.contact2[di, 0]
        clear = contact2 <= 0.0
        if not clear.all():
            base = tuple(c[:, di, 0] for c in self.leg_base)
            gap2 = pair_gaps_of(base, self.arrays.planar, comps, l2, PAIR_FIRST, PAIR_SECOND)
            clear |= np.min(gap2, axis=0) >= contact2
        ok.reshape(-1)[idx[clear]] = True
        return ok


def group_proofs(arrays: DesignArrays, prepared: Prepared, required: float | None = None):
    """What the pose groups (:mod:`.proofs`) prove for the designs ``arrays``: (D, G)
    reachability of every pose of the group and, with ``required``, (D, G) conditioning
    k >= required at every pose of the group (else None)."""
    return prove_groups(_Evaluation(arrays, prepared, ()), required)


def prove_groups(ev: _Evaluation, required: float | None):
    """:func:`group_proofs` for the designs of ``evaluation``.  The (design, group) pairs
    are laid out flat, K = G D of them, so that every operation runs over one long axis."""
    prepared, groups = ev.prepared, ev.prepared.groups
    tried = np.flatnonzero(groups.tried)
    count, size = len(ev.arrays), len(tried)
    if size == 0:
        none = np.zeros((count, len(groups)), dtype=bool)
        return none, None if required is None else none
    di, gi = np.tile(np.arange(count), size), np.repeat(tried, count)

    poses = groups.centers[gi]
    proved, rho = proved_groups(
        ev.arrays.limits,
        di,
        ev.arrays.base,
        ev.arrays.platform,
        ev.arrays.planar,
        prepared.rotation,
        prepared.position,
        poses,
        groups.rotation[gi],
        groups.translation[gi],
    )
    near = None
    if required is not None:
        spread = groups.rotation[gi]
        near = ev.pairs.proved_near(di, poses, rho[ACTUATOR_LEGS], spread, required)
        near = _widen(near, tried, len(groups))
    return _widen(proved, tried, len(groups)), near


def _widen(proved: np.ndarray, tried: np.ndarray, groups: int) -> np.ndarray:
    """(D, G) from the flat proofs (K,) of the groups ``tried`` (pair g D + d); False for
    the other groups."""
    flat = proved.reshape(len(tried), -1)
    out = np.zeros((flat.shape[1], groups), dtype=bool)
    out[:, tried] = flat.T
    return out


def _columns(points: np.ndarray) -> tuple:
    """The x, y, z of points (D, 6, 3) as columns (6, D, 1)."""
    return tuple(np.ascontiguousarray(points[:, :, c].T)[:, :, None] for c in range(3))


class _Running:
    """The largest value over poses seen so far per design, and its pose."""

    def __init__(self, count: int):
        self.value, self.index = np.full(count, -np.inf), np.full(count, -1)

    def add(self, values: np.ndarray, offset: int, rows: np.ndarray) -> None:
        # argmax finds the first NaN of a row, which then counts as infinite.
        best = values.argmax(axis=1)
        top = values[np.arange(len(values)), best]
        top = np.where(np.isnan(top), np.inf, top)
        better = top > self.value[rows]
        self.value[rows[better]] = top[better]
        self.index[rows[better]] = best[better] + offset


_RATINGS = (
    ("torque", "max_torque"),
    ("force", "max_force"),
    ("motor_speed", "max_motor_speed"),
    ("piston_speed", "max_piston_speed"),
)


class _Measures:
    """The Jacobian measures of the designs, chunk by chunk, and their summary."""

    def __init__(self, count: int, n: int, prepared: Prepared, measures, pairs: Pairs):
        self.prepared, self.measures, self.count, self.pairs = prepared, measures, count, pairs
        needs = prepared.needs
        self.required = prepared.task.requirements.min_conditioning
        self.exact_minimum = "conditioning" in measures
        # (D, G) groups whose conditioning is proved, set by the evaluation's proofs.
        self.certified = np.zeros(0) if "conditioning" in needs and not self.exact_minimum else None
        if self.exact_minimum:
            self.proxy = np.empty((count, n))
        self.open: list = []
        self.peaks = (
            {key: _Running(count) for key, _ in _RATINGS} if needs & {"efforts", "speeds"} else {}
        )
        self.blocks = tuple(b for b in ("position", "orientation") if f"{b}_error" in measures)
        self.errors = {b: _Running(count) for b in self.blocks}
        # The largest compliance over the poses: 1 / the weakest stiffness.
        self.compliance = _Running(count) if "stiffness" in needs else None

    def add(self, live: np.ndarray, sl: slice, groups: np.ndarray) -> None:
        """The measures of the designs ``live`` at the poses ``sl`` (of pose groups
        ``groups``)."""
        needs = self.prepared.needs
        shape = (live.size, sl.stop - sl.start)
        di, pi = np.repeat(live, shape[1]), np.tile(np.arange(sl.start, sl.stop), live.size)
        unproved = None
        required = np.full(di.size, -1.0)
        if self.certified is not None:
            unproved = ~self.certified[live][:, groups].reshape(-1)
            required[unproved] = self.required
        speeds = "speeds" in needs
        task = self.prepared.task
        springs = (
            (task.motor_stiffness, task.piston_stiffness) if self.compliance is not None else None
        )
        proxy, proved, peaks, errors, compliance = self.pairs.measures(
            di, pi, required, self.exact_minimum, bool(self.peaks), speeds,
            tuple(b in self.blocks for b in ("position", "orientation")), springs,
        )  # fmt: skip
        if self.exact_minimum:
            self.proxy[live, sl] = proxy.reshape(shape)
        elif unproved is not None:
            idx = np.flatnonzero(unproved & ~proved)
            if idx.size:
                self.open.append((di[idx], pi[idx], proxy[idx]))
        for k, (key, _) in enumerate(_RATINGS[: 4 if speeds else 2] if self.peaks else ()):
            self.peaks[key].add(peaks[k].reshape(shape), sl.start, live)
        for block in self.blocks:
            row = 0 if block == "position" else 1
            self.errors[block].add(errors[row].reshape(shape), sl.start, live)
        if self.compliance is not None:
            self.compliance.add(compliance.reshape(shape), sl.start, live)

    def finish(self, result: BatchResult, rows: np.ndarray, good: np.ndarray) -> None:
        """Measures and violations of the designs ``good`` (reachable at every pose)."""
        req = self.prepared.task.requirements
        out = rows[good]
        if "conditioning" in self.prepared.needs:
            worst, where = np.full(self.count, np.inf), np.full(self.count, -1)
            if self.exact_minimum:
                self._exact_minimum(good, worst, where)
            elif self.open:
                di, pi, proxy = (np.concatenate(x) for x in zip(*self.open, strict=True))
                self._exact_update(di, pi, proxy, worst, where)
            worst, where = worst[good], where[good]
            if self.exact_minimum:
                result.measures["conditioning"][0][out] = worst
                result.measures["conditioning"][1][out] = where
            if req.min_conditioning > 0:
                result.violations[out, 1] = np.maximum(0.0, 1.0 - worst / req.min_conditioning)
        for k, (key, name) in enumerate(_RATINGS):
            if key not in self.peaks:
                continue
            limit = getattr(req, name)
            peak = self.peaks[key]
            if math.isfinite(limit):
                result.violations[out, 2 + k] = np.maximum(0.0, peak.value[good] / limit - 1.0)
            if f"peak_{key}" in self.measures:
                result.measures[f"peak_{key}"][0][out] = peak.value[good]
                result.measures[f"peak_{key}"][1][out] = peak.index[good]
        if self.compliance is not None:
            # N/mm; 0 where a pose is singular (the compliance is not finite there).
            weakest = _S / self.compliance.value[good]
            if req.min_stiffness > 0:
                violation = np.maximum(0.0, 1.0 - weakest / req.min_stiffness)
                result.violations[out, REQUIREMENTS.index("min_stiffness")] = violation
            if "stiffness" in self.measures:
                result.measures["stiffness"][0][out] = weakest
                result.measures["stiffness"][1][out] = self.compliance.index[good]
        for block in self.blocks:
            values = self.errors[block].value[good]
            name = f"{block}_error"
            result.measures[name][0][out] = np.degrees(values) if block == "orientation" else values
            result.measures[name][1][out] = self.errors[block].index[good]

    def _exact_update(self, di, pi, proxy, worst, where) -> None:
        """The exact k at pairs (design di, pose pi) folded into the per-design minima
        ``worst`` and their poses ``where`` (in place); at most MAX_EXACT pairs per
        design, those with the smallest ``proxy``."""
        order = np.lexsort((proxy, di))
        di, pi = di[order], pi[order]
        first = np.concatenate([[True], di[1:] != di[:-1]])
        start = np.maximum.accumulate(np.where(first, np.arange(di.size), 0))
        keep = np.arange(di.size) - start < MAX_EXACT
        di, pi = di[keep], pi[keep]
        k = exact_conditioning(self.pairs.grams(di, pi))
        order = np.lexsort((k, di))
        di, pi, k = di[order], pi[order], k[order]
        first = np.concatenate([[True], di[1:] != di[:-1]])
        di, pi, k = di[first], pi[first], k[first]
        better = k < worst[di]
        worst[di[better]], where[di[better]] = k[better], pi[better]

    def _exact_minimum(self, good: np.ndarray, worst, where) -> None:
        """The smallest k over every pose of the designs ``good`` into ``worst`` and
        ``where``: exact at the CANDIDATES poses of smallest proxy, then every other pose
        proved at least that or computed exactly."""
        n = self.proxy.shape[1]
        take = min(CANDIDATES, n)
        pick = np.argpartition(self.proxy[good], take - 1, axis=1)[:, :take]
        di, pi = np.repeat(good, take), pick.reshape(-1)
        self._exact_update(di, pi, self.proxy[di, pi], worst, where)
        rest = np.zeros((self.count, n), dtype=bool)
        rest[good] = True
        rest[di, pi] = False
        di, pi = np.nonzero(rest)
        proved = self.pairs.measures(di, pi, worst[di], False, False, False)[1]
        di, pi = di[~proved], pi[~proved]
        if di.size:
            self._exact_update(di, pi, self.proxy[di, pi], worst, where)
