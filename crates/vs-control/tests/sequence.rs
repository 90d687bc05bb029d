//! The task sequence: switching when ||e|| < eps for M frames in a row, and
//! each stop outcome.

// Test helpers outside #[test] functions panic on fixture errors by design.
#![allow(clippy::expect_used)]

mod common;

use common::*;
use vs_control::{
    ControlError, ControlOutput, Ibvs, IbvsConfig, IbvsData, Mount, Status, StopOutcome, StopRule,
    Task,
};
use vs_geom::{FeatureState, ImagePoint, Pose, Twist};

fn two_tasks() -> Vec<Task> {
    let a = task_at(
        &Pose::from_vector6(&[0.0, 0.0, 0.6, 0.0, 0.0, 0.0]).expect("finite"),
        &square(),
    );
    let b = task_at(&c_m_o_desired(), &square());
    vec![a, b]
}

/// The features of task `task` offset by `d` along x (so `||e|| = 2 |d|`).
fn offset(task: &Task, d: f64) -> Vec<ImagePoint> {
    task.s_star
        .iter()
        .map(|p| ImagePoint::new(p.x + d, p.y))
        .collect()
}

fn step(ibvs: &Ibvs, data: &mut IbvsData, s: &[ImagePoint], k: usize) -> ControlOutput {
    let z = [0.5; 4];
    ibvs.control(
        data,
        features(s, &z, &[true; 4]).view(),
        k as f64 * 0.04,
        Mount::EyeInHand,
    )
    .expect("valid")
}

/// Scripted errors: ||e|| = 2 |d_k| with d_k = 1e-3 / 2^k. With eps = 1e-5
/// the first frame below is k0 = 8 (2e-3/256 = 7.8e-6); with M = 3 the switch
/// happens at frame k0 + M - 1 = 10, whose twist already serves task 1. Task 1
/// then sees zero error: it converges M frames later, at frame 13; later
/// calls repeat the outcome with a zero twist.
#[test]
fn switches_at_the_right_frame() {
    let tasks = two_tasks();
    let sw = StopRule {
        eps: 1e-5,
        frames: 3,
        max_iterations: 1000,
        diverge_above: 1.0,
        require_measured: false,
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), tasks.clone(), sw).expect("valid");
    let mut data = IbvsData::new(&ibvs);
    let mut k = 0;
    loop {
        let d = 1e-3 / 2f64.powi(k as i32);
        let out = step(&ibvs, &mut data, &offset(&tasks[0], d), k);
        assert!((out.error_norm - 2.0 * d).abs() < 1e-15 || k == 10);
        if k < 10 {
            assert_eq!(out.status, Status::Running, "frame {k}");
            assert_eq!(out.task_index, 0);
            assert!(out.twist.to_vector6().norm() > 0.0);
        } else {
            assert_eq!(out.status, Status::TaskSwitched { from: 0, to: 1 });
            assert_eq!(out.task_index, 1);
            assert_eq!(data.task_index(), 1);
            // the error is now that of task 1, and the twist serves it
            assert!(out.error_norm > 0.01);
            assert!(out.twist.to_vector6().norm() > 1e-3);
            break;
        }
        k += 1;
    }
    for k in 11..=13 {
        let out = step(&ibvs, &mut data, &tasks[1].s_star, k);
        if k < 13 {
            assert_eq!(out.status, Status::Running, "frame {k}");
        } else {
            assert_eq!(out.status, Status::Finished(StopOutcome::Converged));
            assert_eq!(out.twist, Twist::zero());
        }
    }
    let after = step(&ibvs, &mut data, &offset(&tasks[1], 0.3), 14);
    assert_eq!(after.status, Status::Finished(StopOutcome::Converged));
    assert_eq!(after.twist, Twist::zero());
    // reset: back to task 0
    data.reset();
    let out = step(&ibvs, &mut data, &offset(&tasks[0], 0.01), 0);
    assert_eq!((out.status, out.task_index), (Status::Running, 0));
}

/// "In a row": a frame above eps restarts the count.
#[test]
fn a_frame_above_eps_restarts_the_count() {
    let tasks = two_tasks();
    let sw = StopRule {
        eps: 1e-5,
        frames: 3,
        ..Default::default()
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), tasks.clone(), sw).expect("valid");
    let mut data = IbvsData::new(&ibvs);
    // below, below, above, below, below, below -> switch at the 6th frame (k = 5)
    let ds = [1e-6, 1e-6, 1e-3, 1e-6, 1e-6, 1e-6];
    for (k, &d) in ds.iter().enumerate() {
        let out = step(&ibvs, &mut data, &offset(&tasks[0], d), k);
        let expected = if k == 5 {
            Status::TaskSwitched { from: 0, to: 1 }
        } else {
            Status::Running
        };
        assert_eq!(out.status, expected, "frame {k}");
    }
}

/// `require_measured`: a frame below eps with a predicted feature does not
/// count and restarts the count (as a frame above eps does); without the
/// option the same frames switch at the third.
#[test]
fn require_measured_counts_only_measured_frames() {
    let tasks = two_tasks();
    let z = [0.5; 4];
    let s = offset(&tasks[0], 1e-6);
    // measured, predicted (point 2), measured, measured, measured
    let flags = [
        [true; 4],
        [true, true, false, true],
        [true; 4],
        [true; 4],
        [true; 4],
    ];
    for (require, switch_at) in [(true, 4), (false, 2)] {
        let sw = StopRule {
            eps: 1e-5,
            frames: 3,
            require_measured: require,
            ..Default::default()
        };
        let ibvs = Ibvs::new(IbvsConfig::default(), tasks.clone(), sw).expect("valid");
        let mut data = IbvsData::new(&ibvs);
        for (k, m) in flags.iter().enumerate() {
            let out = ibvs
                .control(
                    &mut data,
                    features(&s, &z, m).view(),
                    k as f64 * 0.04,
                    Mount::EyeInHand,
                )
                .expect("valid");
            let expected = if k == switch_at {
                Status::TaskSwitched { from: 0, to: 1 }
            } else {
                Status::Running
            };
            assert_eq!(
                out.status, expected,
                "require_measured {require}, frame {k}"
            );
            if k == switch_at {
                break;
            }
        }
    }
}

/// The frame numbered `max_iterations` stops the run; a huge error stops it
/// as diverged; both latch.
#[test]
fn iteration_limit_and_divergence() {
    let tasks = two_tasks();
    let sw = StopRule {
        eps: 1e-5,
        frames: 3,
        max_iterations: 7,
        diverge_above: 0.5,
        require_measured: false,
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), tasks.clone(), sw).expect("valid");
    let mut data = IbvsData::new(&ibvs);
    for k in 0..7 {
        let out = step(&ibvs, &mut data, &offset(&tasks[0], 0.01), k);
        if k < 6 {
            assert_eq!(out.status, Status::Running);
        } else {
            assert_eq!(out.status, Status::Finished(StopOutcome::IterationLimit));
            assert_eq!(out.twist, Twist::zero());
        }
    }
    assert_eq!(data.finished(), Some(StopOutcome::IterationLimit));
    assert_eq!(data.iteration(), 7);

    let mut data = IbvsData::new(&ibvs);
    let out = step(&ibvs, &mut data, &offset(&tasks[0], 0.01), 0);
    assert_eq!(out.status, Status::Running);
    let out = step(&ibvs, &mut data, &offset(&tasks[0], 0.3), 1);
    assert_eq!(out.status, Status::Finished(StopOutcome::Diverged));
    assert_eq!(out.twist, Twist::zero());
    assert!((out.error_norm - 0.6).abs() < 1e-12);
}

/// A real two-step servo (the grasp of the paper's second experiment: above,
/// then onto): the free-flying camera reaches task 0 (0.6 m), switches, and
/// converges on task 1 (0.5 m).
#[test]
fn two_step_servo() {
    let sw = StopRule {
        eps: 1e-6,
        frames: 3,
        ..Default::default()
    };
    let ibvs = Ibvs::new(IbvsConfig::default(), two_tasks(), sw).expect("valid");
    let run = fly(&ibvs, &square(), c_m_o_initial(), 0.04, 10_000);
    let switches: Vec<usize> = run
        .outputs
        .iter()
        .enumerate()
        .filter(|(_, o)| matches!(o.status, Status::TaskSwitched { from: 0, to: 1 }))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(switches.len(), 1);
    let k = switches[0];
    // at the switch the camera is at task 0's pose
    let (dt, _) = run.poses[k]
        .distance(&Pose::from_vector6(&[0.0, 0.0, 0.6, 0.0, 0.0, 0.0]).expect("finite"));
    assert!(dt < 1e-5);
    // the three frames before were below eps, the one before them was not
    for j in k - 2..=k {
        assert!(run.outputs[j].error_norm < 1e-6 || j == k);
    }
    assert!(run.outputs[k - 3].error_norm >= 1e-6);
    let last = run.outputs.last().expect("frames");
    assert_eq!(last.status, Status::Finished(StopOutcome::Converged));
    let (dt, dr) = run.poses.last().expect("frames").distance(&c_m_o_desired());
    assert!(dt < 1e-5 && dr < 1e-4);
}

/// Bad inputs are errors naming the value, never a panic or a NaN twist.
#[test]
fn bad_inputs_are_errors() {
    let tasks = two_tasks();
    let ibvs = Ibvs::new(
        IbvsConfig {
            interaction: vs_control::InteractionChoice::Current,
            ..Default::default()
        },
        tasks.clone(),
        StopRule::default(),
    )
    .expect("valid");
    let mut data = IbvsData::new(&ibvs);
    let s = offset(&tasks[0], 0.01);
    let z = [0.5; 4];
    let m = [true; 4];
    // arrays of different lengths do not make a feature state
    assert!(matches!(
        FeatureState::from_points(&s, &z[..2], &m),
        Err(vs_geom::GeomError::DimensionMismatch {
            what: "depths",
            expected: 4,
            got: 2
        })
    ));
    // a state of another size is refused by the law
    assert!(matches!(
        ibvs.control(
            &mut data,
            features(&s[..3], &z[..3], &m[..3]).view(),
            0.0,
            Mount::EyeInHand
        ),
        Err(ControlError::DimensionMismatch {
            what: "features",
            expected: 4,
            got: 3
        })
    ));
    assert!(matches!(
        ibvs.control(
            &mut data,
            features(&s, &[0.5, 0.5, -0.1, 0.5], &m).view(),
            0.0,
            Mount::EyeInHand
        ),
        Err(ControlError::DepthTooSmall {
            what: "z",
            index: 2,
            ..
        })
    ));
    assert!(matches!(
        ibvs.control(
            &mut data,
            features(&s, &[0.5, f64::NAN, 0.5, 0.5], &m).view(),
            0.0,
            Mount::EyeInHand
        ),
        Err(ControlError::NonFinite {
            what: "z",
            index: 1,
            ..
        })
    ));
    let mut s_nan = s.clone();
    s_nan[3].y = f64::INFINITY;
    assert!(matches!(
        ibvs.control(
            &mut data,
            features(&s_nan, &z, &m).view(),
            0.0,
            Mount::EyeInHand
        ),
        Err(ControlError::NonFinite {
            what: "s",
            index: 3,
            ..
        })
    ));
    assert!(matches!(
        ibvs.control(
            &mut data,
            features(&s, &z, &m).view(),
            f64::NAN,
            Mount::EyeInHand
        ),
        Err(ControlError::NonFinite { what: "t", .. })
    ));
    let mut e_v_c = vs_geom::VelocityTwistMatrix::identity();
    e_v_c.t.x = f64::NAN;
    assert!(
        ibvs.control(
            &mut data,
            features(&s, &z, &m).view(),
            0.0,
            Mount::EyeToHand { e_v_c: &e_v_c }
        )
        .is_err()
    );
    // a workspace of another model
    let other = Ibvs::new(
        IbvsConfig::default(),
        vec![task_at(&c_m_o_desired(), &square()[..3])],
        StopRule::default(),
    )
    .expect("valid");
    let mut wrong = IbvsData::new(&other);
    assert!(matches!(
        ibvs.control(
            &mut wrong,
            features(&s, &z, &m).view(),
            0.0,
            Mount::EyeInHand
        ),
        Err(ControlError::DimensionMismatch { .. })
    ));
    // construction errors
    assert!(matches!(
        Ibvs::new(IbvsConfig::default(), vec![], StopRule::default()),
        Err(ControlError::NoTasks)
    ));
    let mut short = tasks.clone();
    short[1].z_star.pop();
    assert!(matches!(
        Ibvs::new(IbvsConfig::default(), short, StopRule::default()),
        Err(ControlError::TaskSizeMismatch {
            task: 1,
            what: "z_star",
            ..
        })
    ));
    assert!(matches!(
        Ibvs::new(
            IbvsConfig::default(),
            vec![task_at(&c_m_o_desired(), &square()[..2])],
            StopRule::default()
        ),
        Err(ControlError::TooFewTaskFeatures {
            features: 2,
            min_points: 3
        })
    ));
    // time going backwards within a task with continuity
    let smooth = Ibvs::new(
        IbvsConfig {
            continuity_mu: Some(2.0),
            ..Default::default()
        },
        tasks.clone(),
        StopRule::default(),
    )
    .expect("valid");
    let mut data = IbvsData::new(&smooth);
    smooth
        .control(
            &mut data,
            features(&s, &z, &m).view(),
            1.0,
            Mount::EyeInHand,
        )
        .expect("valid");
    assert!(matches!(
        smooth.control(
            &mut data,
            features(&s, &z, &m).view(),
            0.5,
            Mount::EyeInHand
        ),
        Err(ControlError::TimeBackwards { .. })
    ));
}

/// The configuration and tasks read from TOML and JSON (snake_case enum
/// names, defaults for missing keys, unknown keys refused).
#[test]
fn serde_formats() {
    let config: IbvsConfig = toml::from_str(
        r#"
        interaction = "mean"
        missing = "weight"
        weight_border = 15.0
        continuity_mu = 3.0
        gain = { adaptive = { at_zero = 2.0, at_infinity = 0.3, slope_at_zero = 10.0 } }
        inverse = { dls = { mu = 0.01 } }
        "#,
    )
    .expect("valid toml");
    assert_eq!(config.interaction, vs_control::InteractionChoice::Mean);
    assert_eq!(config.missing, vs_control::MissingPolicy::Weight);
    assert_eq!(config.min_points, 3);
    assert!(config.validate().is_ok());
    assert!(toml::from_str::<IbvsConfig>("gian = 1.0").is_err());
    let json = serde_json::to_string(&config).expect("serializable");
    let back: IbvsConfig = serde_json::from_str(&json).expect("round trip");
    assert_eq!(back, config);
    let task = &two_tasks()[0];
    let back: Task =
        serde_json::from_str(&serde_json::to_string(task).expect("serializable")).expect("json");
    assert_eq!(&back, task);
    let status = serde_json::to_string(&Status::Finished(StopOutcome::TooFewFeatures))
        .expect("serializable");
    assert_eq!(status, r#"{"finished":"too_few_features"}"#);
}
