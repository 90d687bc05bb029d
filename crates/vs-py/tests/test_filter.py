"""The pose filter from Python: the default scheme, its parameters, its
covariance, known directions, NEES and report, and its pickling."""

import copy
import pickle

import numpy as np
import pytest

import vservo

SQUARE = np.array(
    [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
)


def project(c_m_o, points):
    r, t = c_m_o[:3, :3], c_m_o[:3, 3]
    c_p = points @ r.T + t
    return c_p[:, :2] / c_p[:, 2:3]


def test_the_default_scheme_is_the_filter_and_learns_from_one_point():
    truth = vservo.pose_matrix([0.0, 0.0, 0.6, 0.0, 0.0, 0.1])
    model = vservo.pose_matrix([0.02, -0.01, 0.65, 0.05, 0.0, 0.15])
    est = vservo.Estimator(SQUARE, c_m_o_model=model)
    assert est.scheme == "pose_pred_filter_corr"
    assert "pose_pred_filter_corr" in vservo.SCHEMES
    p0 = est.covariance
    assert p0.shape == (6, 6)
    # the prior: 0.5 m and 0.5 rad per axis
    assert np.allclose(np.diag(p0), 0.25)
    assert est.known_directions == 0
    c_v = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(100):
        s = project(truth, SQUARE)
        est.correct(s, visible=np.array([True, False, False, False]))
        est.predict(c_v, 0.04)
        truth = vservo.twist_exp(c_v, dt=-0.04) @ truth
    # one point seen from a translating camera fixes its 3-D position only
    assert est.known_directions == 3
    report = est.filter_report
    assert report["measured"] == 1 and report["accepted"] == 1
    assert report["start"] == "prediction"
    assert est.nees(truth) >= 0.0


def test_filter_parameters_and_their_errors():
    model = vservo.pose_matrix([0.0, 0.0, 0.6, 0.0, 0.0, 0.0])
    est = vservo.Estimator(
        SQUARE, c_m_o_model=model, filter={"prior_translation": 0.1, "robust": "none"}
    )
    assert np.isclose(est.covariance[0, 0], 0.01)
    with pytest.raises(vservo.Error, match="prior_sigma_t"):
        vservo.Estimator(SQUARE, c_m_o_model=model, filter={"prior_translation": -1.0})
    with pytest.raises(ValueError, match="unknown key"):
        vservo.Estimator(SQUARE, c_m_o_model=model, filter={"gian": 1.0})
    with pytest.raises(ValueError, match="robust"):
        vservo.Estimator(SQUARE, c_m_o_model=model, filter={"robust": "cauchy"})
    with pytest.raises(vservo.Error):
        vservo.Estimator(
            SQUARE, "pose_pred_pose_corr", model, filter={"prior_translation": 0.1}
        )
    plain = vservo.Estimator(SQUARE, "pose_pred_pose_corr", model)
    assert plain.covariance is None and plain.known_directions is None
    assert plain.filter_report is None
    with pytest.raises(ValueError, match="no filter"):
        plain.nees(model)


def test_a_filter_pickles_with_its_parameters_and_copies_with_its_state():
    model = vservo.pose_matrix([0.0, 0.0, 0.6, 0.0, 0.0, 0.0])
    est = vservo.Estimator(SQUARE, c_m_o_model=model, filter={"prior_rotation": 0.2})
    est.correct(project(model, SQUARE))
    back = pickle.loads(pickle.dumps(est))
    # the unpickled estimator starts at its initial model, with its prior
    assert np.isclose(back.covariance[3, 3], 0.04)
    branch = copy.deepcopy(est)
    assert np.array_equal(branch.covariance, est.covariance)
    assert branch.covariance[3, 3] < 0.04
