"""Batch evaluation: many designs against every task pose at once, in numpy.

The population of a search shares the task's poses, so the per-pose work (rotations, the
pose groups of :mod:`.proofs`, the twists and the parts of the platform wrench that do not
depend on the design) is done once per task (:func:`prepare`), and the designs come as
arrays (:mod:`.designs`), not as ``Design`` objects.  The (design, pose) pairs are then
evaluated in chunks that stay in the cache, pose chunk after pose chunk:

- the leg vectors of every pair, as the core's lean reachability computes them;
- reachability: proved for whole groups of poses where the group's centre has room to spare
  (:mod:`.proofs`), pose by pose with the core's lean checks elsewhere;
- the Jacobian measures (:mod:`.jacobians`) only for the designs reachable at every pose so
  far: a design that misses a pose is infeasible whatever its measures, and only its share
  of unreachable poses (its violation) is computed further.

Every value equals the core function's to rounding (the tests compare them on perturbed
machines); the search re-checks the designs it returns with the core functions anyway.

Over 400 lines: the chunked evaluation is one pipeline (leg vectors, reachability, measures,
efforts) whose steps share the chunk's arrays; split, every step would pass a dozen of them
on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.interference import PAIR_FIRST, PAIR_SECOND, pair_gaps_of
from ..analysis.reachable import angles_ok, lengths_ok
from ..model.design import Design
from ..model.legs import ACTUATOR_LEGS, MOTOR_LEGS
from ..model.pose import rotation_matrix
from ..model.units import length_scale
from .algebra import exact_conditioning
from .check import REQUIREMENTS
from .designs import DesignArrays, task_designs
from .jacobians import Chunk, prove_conditioning, proved_near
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
#: (design, pose) pairs per chunk: the temporaries of a chunk stay in the cache.
CHUNK = 16384
#: Most (design, pose) pairs evaluated in one go (the stored Q of the exact minimum).
MAX_PAIRS = 1 << 18
#: Poses per design whose conditioning is computed exactly before the certificates.
CANDIDATES = 4
#: Most poses per design computed exactly when the certificates leave more open; beyond
#: it the value is the minimum over the ones computed (an upper bound of the true one).
MAX_EXACT = 64
_S = length_scale("mm")  # metres per mm
#: Leg order (1..6) from actuator order (motor legs, then piston legs).
_LEG_ORDER = np.argsort(ACTUATOR_LEGS)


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
        self.p, self.b = (
            _columns(arrays.platform, ACTUATOR_LEGS),
            _columns(arrays.base, ACTUATOR_LEGS),
        )
        # p_v of every (leg, design) as the rows of one matrix (6 D, 3), actuator order.
        self.P = np.ascontiguousarray(arrays.platform[:, ACTUATOR_LEGS].transpose(1, 0, 2))
        self.P = self.P.reshape(-1, 3)
        used = 2 if arrays.flat else 3
        base = arrays.base[:, ACTUATOR_LEGS].transpose(1, 0, 2).reshape(-1, 3)
        ones = np.ones((len(base), 1))
        self.PB = [np.hstack([self.P[:, :used], ones, -base[:, k : k + 1]]) for k in range(3)]
        self.leg_base = _columns(arrays.base, slice(None))
        self.leg_platform = _columns(arrays.platform, slice(None))
        self.e1 = _columns(arrays.tangents, MOTOR_LEGS, skip_zero=True)
        self.e2 = _columns(arrays.normals, MOTOR_LEGS, skip_zero=True)
        self.L = arrays.length[:, None]

    def run(self, result: BatchResult, rows: np.ndarray) -> None:
        prepared = self.prepared
        count, n = len(self.arrays), len(prepared.task.poses)
        step = max(GROUP, CHUNK // count)
        reach = np.empty((count, n), dtype=bool)
        alive = np.ones(count, dtype=bool)
        wanted = prepared.needs or set(self.measures) - {"footprint"}
        measures = _Measures(count, n, prepared, self.measures) if wanted else None
        proved = self._proofs(measures)
        for start in range(0, n, step):
            sl = slice(start, min(start + step, n))
            groups = prepared.groups.of_pose[sl]
            ok = self._reachable(sl, proved[:, groups])
            reach[:, sl] = ok
            alive &= ok.all(axis=1)
            if measures is None or not alive.any():
                continue
            arm, d = self._legs(sl)
            len2 = _squares(d, slice(3, 6))
            live = np.flatnonzero(alive)
            if live.size < count:
                arm, d = (tuple(x[:, live] for x in v) for v in (arm, d))
                len2 = len2[:, live]
            e1, e2 = (
                tuple(None if c is None else c[:, live] for c in e) for e in (self.e1, self.e2)
            )
            chunk = Chunk(arm, d, len2, e1, e2, self.L[live])
            measures.add(chunk, live, sl, groups)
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

    def _legs(self, poses) -> tuple:
        """R p and the leg vectors (three (6, D, n) each, actuator order) at ``poses`` (a
        slice or indices), each component one matrix product: [p, 1, -B] [R_k; t_k; 1]."""
        R, t = self.prepared.rotation[:, :, poses], self.prepared.position[:, poses]
        used = 2 if self.arrays.flat else 3
        shape = (6, len(self.arrays), -1)
        arm, d = [], []
        for k in range(3):
            arm.append((self.P[:, :used] @ R[k, :used]).reshape(shape))
            rows = np.concatenate([R[k, :used], t[k][None], np.ones((1, t.shape[1]))])
            d.append((self.PB[k] @ rows).reshape(shape))
        return tuple(arm), tuple(d)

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
    centers = groups.centers[tried]
    count, size = len(ev.arrays), len(centers)
    if size == 0:
        none = np.zeros((count, len(groups)), dtype=bool)
        return none, None if required is None else none
    di, gi = np.tile(np.arange(count), size), np.repeat(tried, count)

    def flat(x: np.ndarray) -> np.ndarray:  # (k, D, G) -> (k, K), pair g D + d
        return np.ascontiguousarray(x.transpose(0, 2, 1)).reshape(len(x), -1)

    arm, d = ev._legs(centers)
    arm, d = tuple(flat(x) for x in arm), tuple(flat(x) for x in d)
    len2 = _squares(d, slice(None))
    proved, rho = proved_groups(
        ev.arrays.limits.take(di),
        tuple(c[:, di, 0] for c in ev.leg_base),
        tuple(c[:, di, 0] for c in ev.leg_platform),
        ev.arrays.planar,
        tuple(x[_LEG_ORDER] for x in d),
        tuple(prepared.rotation[k, 2, centers][gi] for k in range(3)),
        groups.rotation[gi],
        groups.translation[gi],
    )
    near = None
    if required is not None:
        e1, e2 = (
            tuple(None if c is None else c[:, None, di, 0] for c in e) for e in (ev.e1, ev.e2)
        )
        center = Chunk(
            tuple(x[:, None] for x in arm), tuple(x[:, None] for x in d), len2[3:, None],
            e1, e2, ev.L[di].T,
        )  # fmt: skip
        norm_p = np.sqrt(sum(c * c for c in ev.p))[:, None, di, 0]
        spread = groups.rotation[gi]
        near = proved_near(center, norm_p, rho[ACTUATOR_LEGS][:, None], spread, required)
        near = _widen(near, tried, len(groups))
    return _widen(proved, tried, len(groups)), near


def _widen(proved: np.ndarray, tried: np.ndarray, groups: int) -> np.ndarray:
    """(D, G) from the flat proofs (K,) of the groups ``tried`` (pair g D + d); False for
    the other groups."""
    flat = proved.reshape(len(tried), -1)
    out = np.zeros((flat.shape[1], groups), dtype=bool)
    out[:, tried] = flat.T
    return out


def _squares(d: tuple, legs: slice) -> np.ndarray:
    """|d|^2 of the legs ``legs`` of leg components d."""
    out = d[0][legs] * d[0][legs]
    out += d[1][legs] * d[1][legs]
    out += d[2][legs] * d[2][legs]
    return out


def _columns(points: np.ndarray, legs, skip_zero: bool = False) -> tuple:
    """The x, y, z of points (D, 6, 3) of ``legs`` as columns (k, D, 1); with
    ``skip_zero`` None for a component that is zero everywhere."""
    out = []
    for c in range(3):
        col = np.ascontiguousarray(points[:, legs, c].T)[:, :, None]
        out.append(None if skip_zero and not np.any(col) else col)
    return tuple(out)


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

    def __init__(self, count: int, n: int, prepared: Prepared, measures):
        self.prepared, self.measures, self.count = prepared, measures, count
        needs = prepared.needs
        self.required = prepared.task.requirements.min_conditioning
        self.exact_minimum = "conditioning" in measures
        # (D, G) groups whose conditioning is proved, set by the evaluation's proofs.
        self.certified = np.zeros(0) if "conditioning" in needs and not self.exact_minimum else None
        if self.exact_minimum:
            self.Q, self.proxy = np.empty((6, 6, count, n)), np.empty((count, n))
        self.open: list = []
        self.peaks = (
            {key: _Running(count) for key, _ in _RATINGS} if needs & {"efforts", "speeds"} else {}
        )
        self.blocks = tuple(b for b in ("position", "orientation") if f"{b}_error" in measures)
        self.errors = {b: _Running(count) for b in self.blocks}
        # The largest compliance over the poses: 1 / the weakest stiffness.
        self.compliance = _Running(count) if "stiffness" in needs else None

    def add(self, chunk: Chunk, live: np.ndarray, sl: slice, groups: np.ndarray) -> None:
        prepared, needs = self.prepared, self.prepared.needs
        size = sl.stop - sl.start
        if "conditioning" in needs:
            if self.exact_minimum:
                self.Q[:, :, live, sl] = chunk.Q.reshape(6, 6, live.size, size)
                self.proxy[live, sl] = chunk.proxy(slice(None)).reshape(live.size, size)
            else:
                idx = np.flatnonzero(~self.certified[live][:, groups])
                if idx.size:
                    idx = idx[~prove_conditioning(chunk.Q[..., idx], self.required)]
                if idx.size:
                    di, ni = np.divmod(idx, size)
                    self.open.append((live[di], ni + sl.start, chunk.Q[..., idx], chunk.proxy(idx)))
        if self.peaks:
            tau, rates = chunk.efforts(prepared, sl, "speeds" in needs)
            shape = (live.size, size)
            sources = [(tau, ("torque", "force"))]
            if rates is not None:
                sources.append((rates, ("motor_speed", "piston_speed")))
            for values, (motors, pistons) in sources:
                np.abs(values, out=values)
                for key, rows in ((motors, slice(0, 3)), (pistons, slice(3, 6))):
                    peak = np.max(values[rows], axis=0).reshape(shape)
                    self.peaks[key].add(peak, sl.start, live)
        if self.blocks:
            for block, values in zip(
                self.blocks, chunk.accuracy(prepared.task, self.blocks), strict=True
            ):
                self.errors[block].add(values.reshape(live.size, size), sl.start, live)
        if self.compliance is not None:
            task = prepared.task
            values = chunk.compliance(task.motor_stiffness, task.piston_stiffness)
            self.compliance.add(values.reshape(live.size, size), sl.start, live)

    def finish(self, result: BatchResult, rows: np.ndarray, good: np.ndarray) -> None:
        """Measures and violations of the designs ``good`` (reachable at every pose)."""
        req = self.prepared.task.requirements
        out = rows[good]
        if "conditioning" in self.prepared.needs:
            if self.exact_minimum:
                worst, where = _exact_minimum(self.Q[:, :, good], self.proxy[good])
            else:
                worst, where = self._open_minimum(good)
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

    def _open_minimum(self, good: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Worst k over the poses the certificates left open (+inf where there are none)."""
        worst, where = np.full(self.count, np.inf), np.full(self.count, -1)
        if self.open:
            di, pi, Q, proxy = (np.concatenate(x, axis=-1) for x in zip(*self.open, strict=True))
            _exact_update(di, pi, Q, proxy, worst, where)
        return worst[good], where[good]


def _exact_update(di, pi, Q, proxy, worst, where) -> None:
    """The exact k at pairs (design di, pose pi) with matrices Q (6, 6, K) folded into the
    per-design minima ``worst`` and their poses ``where`` (in place); at most MAX_EXACT
    pairs per design, those with the smallest ``proxy``."""
    order = np.lexsort((proxy, di))
    di, pi, Q = di[order], pi[order], Q[..., order]
    first = np.concatenate([[True], di[1:] != di[:-1]])
    start = np.maximum.accumulate(np.where(first, np.arange(di.size), 0))
    keep = np.arange(di.size) - start < MAX_EXACT
    di, pi, Q = di[keep], pi[keep], Q[..., keep]
    k = exact_conditioning(Q)
    order = np.lexsort((k, di))
    di, pi, k = di[order], pi[order], k[order]
    first = np.concatenate([[True], di[1:] != di[:-1]])
    di, pi, k = di[first], pi[first], k[first]
    better = k < worst[di]
    worst[di[better]], where[di[better]] = k[better], pi[better]


def _exact_minimum(Q: np.ndarray, proxy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The smallest k per design over every pose, for Q (6, 6, D, n): exact at the
    CANDIDATES poses of smallest ``proxy`` (D, n), then every other pose proved at least
    that or computed exactly."""
    count, n = proxy.shape
    worst, where = np.full(count, np.inf), np.full(count, -1)
    take = min(CANDIDATES, n)
    pick = np.argpartition(proxy, take - 1, axis=1)[:, :take]
    di, pi = np.repeat(np.arange(count), take), pick.reshape(-1)
    _exact_update(di, pi, Q[:, :, di, pi], proxy[di, pi], worst, where)
    done = np.zeros((count, n), dtype=bool)
    done[di, pi] = True
    flat = Q.reshape(6, 6, -1)
    required = np.repeat(worst, n)
    proved = np.empty(count * n, dtype=bool)
    step = 4 * CHUNK
    for s in range(0, count * n, step):
        part = slice(s, s + step)
        proved[part] = prove_conditioning(flat[..., part], required[part])
    di, pi = np.nonzero(~proved.reshape(count, n) & ~done)
    if di.size:
        _exact_update(di, pi, Q[:, :, di, pi], proxy[di, pi], worst, where)
    return worst, where
