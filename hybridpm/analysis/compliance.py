"""Principal stiffnesses, compliance ellipsoids and the weakest stiffness of the platform.

K mixes N/m, N/rad and N m/rad, so its own eigenvalues mean nothing; the translational
and rotational parts are separated the way a load separates them:

- **translational**: a force at the platform origin with no moment, the platform free to
  turn.  The deflection is C_tt f with C = K^-1; the stiffness is its inverse, the Schur
  complement S_t = K_tt - K_tr K_rr^-1 K_rt (N/m).
- **rotational**: a pure moment, the origin free to move: S_r = K_rr - K_rt K_tt^-1 K_tr
  (N m/rad), the inverse of C_rr.

Their eigenvalues are the principal stiffnesses, weakest first, with unit eigenvectors as
directions; the compliance ellipsoid (the deflections under unit loads of every direction)
has the semi-axes 1 / stiffness along the same directions.  The Schur complements are
taken with a pseudo-inverse, so a first-kind singular pose (K singular, the platform
movable with every actuator locked) gives a zero stiffness along the free motion instead
of a failure.  Without symmetry (a dead couple) the singular values and right singular
vectors of S replace the eigenpairs: the ellipsoid is still the image of the unit sphere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics.jacobian import SINGULARITY_TOL, constraint_jacobians, singularity
from ..model.design import Design
from ..model.pose import as_batch
from ..model.units import DEFAULT_LENGTH_UNIT, si_design, si_linear
from .elastic import ActuatorStiffness, PlatformLoad
from .stiffness import over_chunks
from .stiffness_kernel import SMALL_BATCH, ElasticLegs, inverse3, symmetric_eigenvalues3

#: Floor added to the diagonal of a block before inverting it, as a fraction of the
#: (homogeneous) norm of K: the rounding level, so that it changes nothing but the inverse
#: of a singular block, which it turns into a pseudo-inverse.
ZERO_TOL = 1e-15

_T, _R = slice(0, 3), slice(3, 6)


@dataclass(frozen=True)
class Compliance:
    """Principal stiffnesses and compliance ellipsoids (leading N dropped for one pose).

    Attributes
    ----------
    stiffness : array (N, 6, 6)
        The stiffness matrix K they come from (SI).
    translational_stiffness : array (N, 3)
        N/m, weakest first: the platform origin under a force there, free to turn.
        Negative where a loaded platform is unstable.
    translational_directions : array (N, 3, 3)
        Unit directions as columns, in the order of the stiffnesses.
    translational_axes : array (N, 3)
        Semi-axes of the translational compliance ellipsoid, 1 / stiffness (m/N): the
        deflection under a 1 N force along each direction.
    rotational_stiffness, rotational_directions, rotational_axes
        The same for a pure moment, the origin free to move: N m/rad and rad/(N m).
    """

    stiffness: np.ndarray
    translational_stiffness: np.ndarray
    translational_directions: np.ndarray
    translational_axes: np.ndarray
    rotational_stiffness: np.ndarray
    rotational_directions: np.ndarray
    rotational_axes: np.ndarray

    @property
    def min_translational(self) -> np.ndarray:
        """The weakest translational stiffness (N/m), scalar or (N,)."""
        return self.translational_stiffness[..., 0]

    @property
    def min_rotational(self) -> np.ndarray:
        """The weakest rotational stiffness (N m/rad), scalar or (N,)."""
        return self.rotational_stiffness[..., 0]


def reduced_stiffness(K: np.ndarray, length: float) -> np.ndarray:
    """The Schur complements of K (6, 6, n): (2, 3, 3, n), S_t in N/m then S_r in N m/rad.

    ``length`` (m) weights rotations for the rounding floor of the inverses.  Non-finite K
    (a second-kind singularity) gives NaN.  Below ``SMALL_BATCH`` poses by LAPACK, as the
    inverses of the diagonal blocks of (K + floor)^-1 (the same complements).
    """
    n = K.shape[2]
    finite = np.all(np.isfinite(K), axis=(0, 1))
    K = np.where(finite, K, 0.0)
    tt, tr, rt, rr = K[_T, _T], K[_T, _R], K[_R, _T], K[_R, _R]
    weight = np.array([1.0] * 3 + [length] * 3)
    norm = np.sqrt(((K / np.outer(weight, weight)[:, :, None]) ** 2).sum(axis=(0, 1)))
    # Masked (non-finite) matrices are zero here: any floor keeps their inverses finite.
    floor = np.where(finite, ZERO_TOL * norm, 1.0)
    if n < SMALL_BATCH:
        scale = np.diag(weight**2)[:, :, None]
        C = np.linalg.inv((K + floor * scale).transpose(2, 0, 1))
        blocks = np.concatenate([C[:, _T, _T], C[:, _R, _R]])
        S = np.linalg.inv(blocks).reshape(2, n, 3, 3).transpose(0, 2, 3, 1)
    else:
        S = np.stack([tt, rr])
        inner = np.einsum("abn,bcn->acn", tr, inverse3(rr, floor * length**2))
        S[0] -= np.einsum("abn,bcn->acn", inner, rt)
        inner = np.einsum("abn,bcn->acn", rt, inverse3(tt, floor))
        S[1] -= np.einsum("abn,bcn->acn", inner, tr)
    S[..., ~finite] = np.nan
    return S


def _principal(S: np.ndarray, symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    """Stiffnesses (M, 3), weakest first, and unit directions (M, 3, 3) of S (M, 3, 3)."""
    bad = ~np.all(np.isfinite(S), axis=(1, 2))
    S = np.where(bad[:, None, None], 0.0, S)
    if symmetric:
        values, vectors = np.linalg.eigh(0.5 * (S + np.swapaxes(S, 1, 2)))
    else:
        _, sv, Vt = np.linalg.svd(S)
        values, vectors = sv[:, ::-1], np.swapaxes(Vt, 1, 2)[:, :, ::-1]
    values[bad], vectors[bad] = np.nan, np.nan
    return values, vectors


def compliance_from(K, length: float, symmetric: bool | None = None, infinite=None) -> Compliance:
    """:class:`Compliance` of stiffness matrices K (6, 6) or (N, 6, 6) (SI).

    ``length`` is the characteristic length in m; ``symmetric`` None tests K itself
    (to 1e-9 of its norm); ``infinite`` (N,) marks matrices to take as infinite (NaN
    principal values), as non-finite ones are.
    """
    arr = np.asarray(K, dtype=float)
    single = arr.ndim == 2
    arr = arr[None] if single else arr
    if infinite is not None:
        arr = np.where(np.asarray(infinite)[:, None, None], np.nan, arr)
    if symmetric is None:
        with np.errstate(invalid="ignore"):
            skew = np.abs(arr - np.swapaxes(arr, 1, 2)).max(initial=0.0)
            symmetric = not skew > 1e-9 * np.nanmax(np.abs(arr), initial=0.0)
    n = len(arr)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        S = reduced_stiffness(arr.transpose(1, 2, 0), length)
        values, vectors = _principal(S.transpose(0, 3, 1, 2).reshape(2 * n, 3, 3), symmetric)
        axes = 1.0 / values
    out = [np.asarray(K, dtype=float).reshape(arr.shape)]
    for part in (slice(0, n), slice(n, 2 * n)):
        out += [values[part], vectors[part], axes[part]]
    if single:
        out = [f[0] for f in out]
    return Compliance(*out)


def compliance(
    design: Design,
    poses,
    actuators: ActuatorStiffness,
    load: PlatformLoad | None = None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
) -> Compliance:
    """Principal stiffnesses and compliance ellipsoids at equilibrium poses (6,) or (N, 6).

    Arguments as :func:`hybridpm.analysis.stiffness.stiffness_matrix`.  NaN at a
    second-kind singularity, where K is infinite (:func:`singular_directions` says along
    what); zero along the free motion of a first-kind one.
    """
    arr, single = as_batch(poses, 6)
    length = si_design(design, length_unit).characteristic_length
    symmetric = load is None or load.conservative
    n = len(arr)
    fields = [np.empty(shape) for shape in [(n, 6, 6)] + [(n, 3), (n, 3, 3), (n, 3)] * 2]

    def work(rows: slice, K: np.ndarray, legs: ElasticLegs) -> None:
        part = compliance_from(K.transpose(2, 0, 1), length, symmetric, legs.second_kind(length))
        for out, value in zip(fields, vars(part).values(), strict=True):
            out[rows] = value

    over_chunks(design, arr, actuators, load, length_unit, stewart, work)
    if single:
        fields = [f[0] for f in fields]
    return Compliance(*fields)


def weakest_stiffness(
    design: Design,
    poses,
    actuators: ActuatorStiffness,
    load: PlatformLoad | None = None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Weakest translational (N/m) and rotational (N m/rad) stiffness at equilibrium poses
    (6,) or (N, 6): the first entries of :func:`compliance`, without the directions.

    Batched in chunks over every core, keeping no 6 x 6 matrices; ``load`` must be
    conservative (no dead couple).  Zero along a first-kind singularity's free motion,
    NaN at a second-kind one.
    """
    if load is not None and not load.conservative:
        raise ValueError("weakest_stiffness takes a conservative load (no dead couple)")
    arr, single = as_batch(poses, 6)
    length = si_design(design, length_unit).characteristic_length
    out = np.empty((2, len(arr)))

    def work(rows: slice, K: np.ndarray, legs: ElasticLegs) -> None:
        K[..., legs.second_kind(length)] = np.nan
        S = reduced_stiffness(K, length).transpose(1, 2, 0, 3).reshape(3, 3, -1)
        out[:, rows] = symmetric_eigenvalues3(0.5 * (S + S.transpose(1, 0, 2)))[0].reshape(2, -1)

    over_chunks(design, arr, actuators, load, length_unit, stewart, work)
    return (out[0, 0], out[1, 0]) if single else (out[0], out[1])


def min_stiffness(
    design: Design,
    poses,
    motor_stiffness,
    piston_stiffness,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """Weakest translational (N/m) and rotational (N m/rad) stiffness of the unloaded
    platform at poses (6,) or (N, 6), an objective for design optimisation.

    ``motor_stiffness`` (N m/rad) and ``piston_stiffness`` (N/m): one or three numbers
    each.  See :func:`weakest_stiffness`.
    """
    actuators = ActuatorStiffness(motor=motor_stiffness, piston=piston_stiffness)
    return weakest_stiffness(design, poses, actuators, None, length_unit, stewart=stewart)


@dataclass(frozen=True)
class SingularDirections:
    """What a singular pose does to the stiffness (SI).

    Attributes
    ----------
    kind : str
        "none", "first kind", "second kind" or "combined" (thesis naming).
    compliant : array (6,) or None
        First kind and combined: the motion (dp in m, dphi in rad) the platform can make
        with every actuator locked, scaled to |dp|^2 + (L dphi)^2 = 1 (L the characteristic
        length): the compliance is infinite along it.
    rigid : dict
        Second kind and combined: motor index (0..2) -> the unit force direction n (3,) at
        its leg's anchor along which the platform cannot move (the leg lies on its axis,
        so the motor holds any force along n with no torque: infinite stiffness), while the
        motor itself turns freely.

    At a degenerate pose (a leg of zero length) only ``kind`` is given.
    """

    kind: str
    compliant: np.ndarray | None
    rigid: dict


def singular_directions(
    design: Design, pose, length_unit=DEFAULT_LENGTH_UNIT, tol: float = SINGULARITY_TOL
) -> SingularDirections:
    """The class of one pose (6,) and its directions of infinite compliance or stiffness."""
    arr, _ = as_batch(pose, 6)
    ds = si_design(design, length_unit)
    length = ds.characteristic_length
    # A degenerate pose (a leg of zero length) has no finite Jacobian: its class only.
    with np.errstate(invalid="ignore", divide="ignore"):
        kind = str(np.atleast_1d(singularity(design, arr, tol))[0])
        jx, jq = constraint_jacobians(ds, si_linear(arr, length_unit))
    finite = bool(np.all(np.isfinite(jx)) and np.all(np.isfinite(jq)))
    compliant = None
    if kind in ("first kind", "combined") and finite:
        h = jx[0].copy()
        h[:, 3:] /= length
        y = np.linalg.svd(h)[2][-1]
        compliant = np.concatenate([y[:3], y[3:] / length])
    rigid = {}
    if kind in ("second kind", "combined") and finite:
        for m in np.flatnonzero(np.abs(jq[0, :3]) < tol * length):
            rigid[int(m)] = jx[0, m, :3] / np.linalg.norm(jx[0, m, :3])
    return SingularDirections(kind, compliant, rigid)
