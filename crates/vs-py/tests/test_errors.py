"""Every bad input raises a vservo exception with the Rust message; arrays of
the wrong shape or dtype name the expected shape."""

from __future__ import annotations

import numpy as np
import pytest

import vservo as vs

O_POINTS = np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]])
MODEL = np.array([0.0, 0.0, 0.6, 0.0, 0.0, 0.1])


def estimator(scheme="pose_pred_pose_corr"):
    return vs.Estimator(O_POINTS, scheme, MODEL)


def law():
    return vs.Ibvs(vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS))


def test_exception_hierarchy():
    assert issubclass(vs.InvalidValueError, vs.Error) and issubclass(vs.InvalidValueError, ValueError)
    assert issubclass(vs.ShapeError, vs.InvalidValueError)
    assert issubclass(vs.NotFoundError, vs.Error) and issubclass(vs.NotFoundError, FileNotFoundError)


@pytest.mark.parametrize(
    "bad, expected",
    [
        (np.zeros((4, 3)), "float64 array of shape (4, 2)"),
        (np.zeros((3, 2)), "float64 array of shape (4, 2)"),
        (np.zeros((4, 2), dtype=np.float32), "got float32 array of shape (4, 2)"),
        (np.zeros((4, 2), dtype=np.int64), "got int64 array of shape (4, 2)"),
        (np.zeros(8), "got float64 array of shape (8,)"),
        ("s", "got str"),
    ],
)
def test_measurements_shape_and_dtype(bad, expected):
    est = estimator()
    with pytest.raises(vs.ShapeError) as e:
        est.correct(bad)
    assert "expected a float64 array of shape (4, 2)" in str(e.value)
    assert expected in str(e.value)


def test_visibility_mask_dtype_and_shape():
    est = estimator()
    s = np.zeros((4, 2))
    with pytest.raises(vs.ShapeError, match=r"visible: expected a bool array of shape \(4,\)"):
        est.correct(s, np.ones(4))
    with pytest.raises(vs.ShapeError, match=r"shape \(4,\), got bool array of shape \(3,\)"):
        est.correct(s, np.ones(3, dtype=bool))


def test_non_finite_measurement():
    est = estimator()
    s = np.zeros((4, 2))
    s[2, 1] = np.nan
    with pytest.raises(vs.InvalidValueError, match=r"s\[2\]"):
        est.correct(s)
    # hidden features may hold NaN
    est.correct(s, np.array([True, True, False, True]))


def test_estimator_constructor_errors():
    with pytest.raises(vs.InvalidValueError, match="unknown scheme name"):
        vs.Estimator(O_POINTS, "pose_pred_magic", MODEL)
    with pytest.raises(vs.ShapeError, match=r"o_points: expected a float64 array of shape \(N, 3\)"):
        vs.Estimator(O_POINTS[:, :2], "pose_pred_pose_corr", MODEL)
    with pytest.raises(vs.ShapeError, match=r"\(4, 4\) \(homogeneous\) or \(6,\)"):
        vs.Estimator(O_POINTS, "pose_pred_pose_corr", np.zeros(5))
    with pytest.raises(vs.InvalidValueError):
        vs.Estimator(O_POINTS, "pose_pred_pose_corr", [0.0, 0.0, -1.0, 0.0, 0.0, 0.0])  # behind the camera
    with pytest.raises(vs.InvalidValueError, match="min_points"):
        vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL, min_points=2)
    with pytest.raises(vs.InvalidValueError, match="iterations"):
        vs.Estimator(O_POINTS, "pose_pred_image_corr", MODEL, iterations=3)
    with pytest.raises(vs.InvalidValueError):
        vs.Estimator(O_POINTS, "pose_pred_pose_corr", MODEL, iterations=0)
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(vs.InvalidValueError):
        vs.Estimator(O_POINTS, "pose_pred_pose_corr", bad)


def test_predict_errors():
    est = estimator()
    with pytest.raises(vs.InvalidValueError, match="period"):
        est.predict(np.zeros(6), 0.0)
    with pytest.raises(vs.InvalidValueError, match="period"):
        est.predict(np.zeros(6), -0.04)
    with pytest.raises(vs.InvalidValueError):
        est.predict(np.array([0.0, np.inf, 0, 0, 0, 0]), 0.04)
    with pytest.raises(vs.ShapeError, match=r"c_v: expected a float64 array of shape \(6,\)"):
        est.predict(np.zeros(5), 0.04)
    with pytest.raises(vs.InvalidValueError, match="either c_v and tau, or displacement"):
        est.predict(np.zeros(6))
    with pytest.raises(vs.InvalidValueError, match="either c_v and tau, or displacement"):
        est.predict(np.zeros(6), 0.04, displacement=np.eye(4))
    with pytest.raises(vs.ShapeError):
        est.predict(displacement=np.eye(3))


def test_control_errors():
    ibvs = law()
    s, z, m = estimator().estimate()
    with pytest.raises(vs.ShapeError, match=r"z: expected a float64 array of shape \(4,\)"):
        ibvs.control((s, z[:3], m), 0.0)
    with pytest.raises(vs.ShapeError, match=r"measured: expected a bool array"):
        ibvs.control((s, z, m.astype(np.uint8)), 0.0)
    with pytest.raises(vs.InvalidValueError, match="an Estimator or a tuple"):
        ibvs.control([s, z, m], 0.0)
    ibvs.control((s, z, m), 1.0)
    z_bad = z.copy()
    z_bad[0] = np.nan
    current = vs.Ibvs(vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS), interaction="current")
    with pytest.raises(vs.InvalidValueError):
        current.control((s, z_bad, m), 0.0)
    s_bad = s.copy()
    s_bad[1, 0] = np.inf
    with pytest.raises(vs.InvalidValueError):
        law().control((s_bad, z, m), 0.0)
    # an estimator of another size
    with pytest.raises(vs.InvalidValueError):
        law().control(vs.Estimator(O_POINTS[:3], "pose_pred_pose_corr", MODEL), 0.0)


def test_law_constructor_errors():
    task = vs.Task.from_pose([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], O_POINTS)
    with pytest.raises(vs.InvalidValueError, match="gain"):
        vs.Ibvs(task, gain=-1.0)
    with pytest.raises(vs.InvalidValueError, match="unknown key"):
        vs.Ibvs(task, gain={"at_zero": 1.0, "lambda": 2.0})
    with pytest.raises(vs.InvalidValueError, match="interaction"):
        vs.Ibvs(task, interaction="sideways")
    with pytest.raises(vs.InvalidValueError, match="missing = \"ignore\""):
        vs.Ibvs(task, missing="ignore")
    with pytest.raises(vs.InvalidValueError, match="rcond and mu"):
        vs.Ibvs(task, rcond=1e-6, mu=0.1)
    with pytest.raises(vs.InvalidValueError, match="eps"):
        vs.StopRule(eps=0.0)
    with pytest.raises(vs.InvalidValueError, match="tasks"):
        vs.Ibvs("task")
    flat = vs.Task(np.zeros((4, 2)), np.array([0.5, 0.5, 0.0, 0.5]))  # a depth of 0
    with pytest.raises(vs.InvalidValueError, match=r"z_star\[2\] = 0 m"):
        vs.Ibvs(flat)
    with pytest.raises(vs.ShapeError, match=r"z_star: expected a float64 array of shape \(4,\)"):
        vs.Task(np.zeros((4, 2)), np.ones(3))


def test_robot_errors(tmp_path):
    with pytest.raises(vs.InvalidValueError, match="not a bundled robot"):
        vs.Robot("r2d2")
    with pytest.raises(vs.NotFoundError, match="no such file"):
        vs.Robot(urdf=tmp_path / "missing.urdf", base="a", tip="b")
    with pytest.raises(vs.InvalidValueError, match="base and tip"):
        vs.Robot(urdf=vs_file(tmp_path, "x.urdf", "<robot/>"))
    bad = vs_file(tmp_path, "bad.urdf", "<robot name='r'><link name='a'/>")
    with pytest.raises(vs.InvalidValueError):
        vs.Robot(urdf=bad, base="a", tip="b")
    with pytest.raises(vs.InvalidValueError):
        vs.Robot("panda", tip="no_such_link")
    panda = vs.Robot("panda")
    with pytest.raises(vs.ShapeError, match=r"q: expected a float64 array of shape \(7,\)"):
        panda.fk(np.zeros(6))
    with pytest.raises(vs.InvalidValueError):
        panda.fk(np.full(7, np.nan))
    with pytest.raises(vs.InvalidValueError, match="frame"):
        panda.jacobian(np.zeros(7), frame="world")
    rig = vs.EyeInHand(panda, np.eye(4))
    with pytest.raises(vs.ShapeError, match=r"c_v: expected a float64 array of shape \(6,\)"):
        rig.joint_velocity(np.zeros(7), np.zeros(7))
    with pytest.raises(vs.InvalidValueError):
        rig.joint_velocity(np.zeros(7), np.array([np.nan, 0, 0, 0, 0, 0]))
    with pytest.raises(vs.InvalidValueError, match="a Robot or a bundled"):
        vs.EyeInHand(3, np.eye(4))


def vs_file(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_vision_errors():
    det = vs.Detector(32, 24)
    with pytest.raises(vs.ShapeError, match=r"uint8 array of shape \(H, W\) or \(H, W, 3\)"):
        det.detect(np.zeros((24, 32), dtype=np.float64))
    with pytest.raises(vs.ShapeError, match=r"got uint8 array of shape \(24, 32, 4\)"):
        det.detect(np.zeros((24, 32, 4), dtype=np.uint8))
    with pytest.raises(vs.InvalidValueError, match="built for 32 x 24"):
        det.detect(np.zeros((32, 24), dtype=np.uint8))
    with pytest.raises(vs.InvalidValueError, match="background"):
        vs.Detector(32, 24, threshold=30, background=40)
    with pytest.raises(vs.InvalidValueError):
        vs.Detector(0, 24)
    trk = vs.Tracker(4)
    det.detect(np.zeros((24, 32), dtype=np.uint8))
    with pytest.raises(vs.ShapeError, match=r"predicted: expected a float64 array of shape \(4, 2\)"):
        trk.associate(det, np.zeros((3, 2)))
    with pytest.raises(vs.InvalidValueError, match="gating"):
        vs.Tracker(4, gating="nearest")
    with pytest.raises(vs.InvalidValueError):
        vs.Tracker(4, gate_px=-1.0)


def test_sim_errors(tmp_path):
    with pytest.raises(vs.NotFoundError):
        vs.run_scenario(tmp_path / "none.toml")
    with pytest.raises(FileNotFoundError):
        vs.run_campaign(tmp_path / "none.toml")
    bad = vs_file(tmp_path, "bad.toml", "period = -1\n")
    with pytest.raises(vs.InvalidValueError, match="bad.toml"):
        vs.run_scenario(bad)
    with pytest.raises(vs.InvalidValueError, match="bad.toml"):
        vs.check_scenario(bad)
    typo = vs_file(tmp_path, "typo.toml", "perod = 0.04\n")
    with pytest.raises(vs.InvalidValueError, match="perod"):
        vs.run_scenario(typo)


def test_camera_and_geometry_errors():
    with pytest.raises(vs.InvalidValueError):
        vs.Camera(px=-1.0)
    with pytest.raises(vs.ShapeError, match=r"uv: expected a float64 array of shape \(N, 2\)"):
        vs.Camera().to_normalized(np.zeros((4, 3)))
    with pytest.raises(vs.InvalidValueError):
        vs.project([0.0, 0.0, -0.5, 0.0, 0.0, 0.0], O_POINTS)
    with pytest.raises(vs.InvalidValueError, match="dt"):
        vs.twist_exp(np.zeros(6), float("nan"))


def test_measurements_object_errors():
    m = vs.Measurements(4)
    with pytest.raises(vs.InvalidValueError, match="out of range"):
        m.hide(4)
    with pytest.raises(vs.InvalidValueError):
        vs.Measurements(0)
    with pytest.raises(vs.InvalidValueError, match="not to a Measurements"):
        estimator().correct(m, np.ones(4, dtype=bool))
    with pytest.raises(vs.InvalidValueError):
        estimator().correct(vs.Measurements(3))
