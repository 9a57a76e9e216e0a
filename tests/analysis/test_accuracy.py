"""Accuracy and the Stewart counterpart at degenerate poses: singular, without warnings."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from support import zero_length_cases

from hybridpm.analysis.accuracy import (
    dexterity,
    error_ellipsoid,
    stewart_forward_jacobian,
    stewart_inverse_jacobian,
)
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.kinematics.inverse import leg_vectors
from hybridpm.model.legs import ACTUATOR_LEGS


@settings(max_examples=25, deadline=None)
@given(zero_length_cases())
def test_a_leg_of_zero_length_makes_the_stewart_counterpart_singular(case):
    design, leg, pose = case
    batch = np.stack([pose, design.reset_pose])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rows = stewart_inverse_jacobian(design, batch)
        dex = dexterity(design, batch, stewart=True)
        with pytest.raises(np.linalg.LinAlgError):
            stewart_forward_jacobian(design, batch)
        with pytest.raises(np.linalg.LinAlgError):
            error_ellipsoid(design, pose, stewart=True)
    assert np.isnan(rows[0, leg]).all() and np.isfinite(rows[1]).all()
    # Independent route for the regular pose: singular values of the scaled rows.
    h = rows[1].copy()
    h[:, 3:] /= design.characteristic_length
    sv = np.linalg.svd(h, compute_uv=False)
    assert dex[0] == 0.0 and dex[1] == pytest.approx(sv[-1] / sv[0], rel=1e-12)


@settings(max_examples=15, deadline=None)
@given(zero_length_cases())
def test_readings_have_no_derivative_for_a_leg_of_zero_length(case):
    design, _, pose = case
    params = GeometryParameters(design)
    values = params.values(design)
    # The legs of exactly zero length in the machine the parameters rebuild.
    zero = np.all(leg_vectors(params.design(values), pose)[ACTUATOR_LEGS] == 0.0, axis=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        G = params.jacobian(values, np.stack([pose, design.reset_pose]))
    assert np.isnan(G[0, zero]).any(axis=1).all() and np.isfinite(G[0, ~zero]).all()
    assert np.isfinite(G[1]).all()
