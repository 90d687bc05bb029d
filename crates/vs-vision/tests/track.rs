//! The tracker: gating, the global assignment, ambiguity, and the
//! constructed clutter case where the gated tracker makes no wrong
//! association and the baseline does.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{source, square_dots};
use vs_geom::{CameraIntrinsics, ImageWindow, Pixel, Pose};
use vs_vision::{
    Blob, Detection, Detector, DetectorConfig, FeatureMatch, Gating, RenderConfig, Renderer, Scene,
    Tracker, TrackerConfig, VisionError,
};

fn det(u: f64, v: f64) -> Detection {
    Detection {
        centroid: Pixel::new(u, v),
        area: 20,
        mass: 1000.0,
        ..Detection::default()
    }
}

fn config(gating: Gating) -> TrackerConfig {
    TrackerConfig {
        gating,
        ..TrackerConfig::default()
    }
}

#[test]
fn gate_and_global_assignment() {
    let mut t = Tracker::new(2, 8, config(Gating::Predicted)).unwrap();
    // feature 0 at (100, 100), feature 1 at (108, 100); detections at (105,
    // 100) and (113, 100): greedy nearest would give both the first to
    // feature 1 (3 px) or feature 0 (5 px); the global optimum is 0 -> a, 1 -> b
    let d = [det(105.0, 100.0), det(113.0, 100.0)];
    let m = t
        .associate(
            &d,
            &[Pixel::new(100.0, 100.0), Pixel::new(108.0, 100.0)],
            None,
        )
        .unwrap();
    assert_eq!(m[0].detection(), Some(0));
    assert_eq!(m[1].detection(), Some(1));
    // out of the 12 px gate
    let m = t
        .associate(
            &[det(130.0, 100.0)],
            &[Pixel::new(100.0, 100.0), Pixel::new(f64::NAN, 0.0)],
            None,
        )
        .unwrap();
    assert_eq!(m[0], FeatureMatch::NoCandidate);
    assert_eq!(
        m[1],
        FeatureMatch::NoCentre,
        "no finite prediction, no gate"
    );
}

#[test]
fn ambiguous_detections_are_rejected() {
    let mut t = Tracker::new(1, 8, config(Gating::Predicted)).unwrap();
    // two free detections 4.0 and 5.0 px away: within the 2 px margin
    let d = [det(104.0, 50.0), det(95.0, 50.0)];
    let m = t.associate(&d, &[Pixel::new(100.0, 50.0)], None).unwrap();
    assert_eq!(m[0], FeatureMatch::Ambiguous);
    // 4.0 and 7.0 px: clear
    let d = [det(104.0, 50.0), det(93.0, 50.0)];
    let m = t.associate(&d, &[Pixel::new(100.0, 50.0)], None).unwrap();
    assert!(
        matches!(m[0], FeatureMatch::Associated { detection: 0, distance_px } if (distance_px - 4.0).abs() < 1e-12)
    );
}

#[test]
fn seen_features_follow_the_predicted_motion() {
    let mut t = Tracker::new(1, 8, config(Gating::Predicted)).unwrap();
    t.associate_around(&[det(50.0, 50.0)], &[Pixel::new(50.0, 50.0)])
        .unwrap();
    // the predicted position is 30 px off (a model still converging), the
    // predicted motion of 6 px a frame is right: the feature stays tracked
    for k in 1..10 {
        let u = 50.0 + 6.0 * k as f64;
        let predicted = [Pixel::new(u + 30.0, 50.0)];
        let motion = [Pixel::new(6.0, 0.0)];
        let m = t
            .associate(&[det(u, 50.0)], &predicted, Some(&motion))
            .unwrap();
        assert_eq!(m[0].detection(), Some(0), "frame {k}");
    }
    // without the motion, the 30 px error is out of the gate
    let m = t
        .associate(&[det(110.0, 50.0)], &[Pixel::new(140.0, 50.0)], None)
        .unwrap();
    assert_eq!(m[0], FeatureMatch::NoCandidate);
    // lost last frame: re-acquired around the predicted position only
    let m = t
        .associate(
            &[det(200.0, 50.0)],
            &[Pixel::new(203.0, 50.0)],
            Some(&[Pixel::new(90.0, 0.0)]),
        )
        .unwrap();
    assert_eq!(m[0].detection(), Some(0));
}

#[test]
fn last_seen_gating_follows_its_own_associations() {
    let mut t = Tracker::new(1, 8, config(Gating::LastSeen)).unwrap();
    let ignored = [Pixel::new(0.0, 0.0)];
    let m = t.associate(&[det(50.0, 50.0)], &ignored, None).unwrap();
    assert_eq!(m[0], FeatureMatch::NoCentre, "never seen, no gate");
    t.associate_around(&[det(50.0, 50.0)], &[Pixel::new(51.0, 50.0)])
        .unwrap();
    assert_eq!(t.last_seen()[0], Some(Pixel::new(50.0, 50.0)));
    // moves by 5 px a frame: followed
    for k in 1..10 {
        let u = 50.0 + 5.0 * k as f64;
        let m = t.associate(&[det(u, 50.0)], &ignored, None).unwrap();
        assert_eq!(m[0].detection(), Some(0), "frame {k}");
    }
    // jumps by 20 px: lost
    let m = t.associate(&[det(115.0, 50.0)], &ignored, None).unwrap();
    assert_eq!(m[0], FeatureMatch::NoCandidate);
}

#[test]
fn bad_input() {
    assert!(Tracker::new(0, 8, TrackerConfig::default()).is_err());
    let bad = TrackerConfig {
        gate_px: -1.0,
        ..TrackerConfig::default()
    };
    assert!(Tracker::new(2, 8, bad).is_err());
    let mut t = Tracker::new(2, 1, TrackerConfig::default()).unwrap();
    assert!(matches!(
        t.associate(&[], &[Pixel::new(0.0, 0.0)], None),
        Err(VisionError::LengthMismatch {
            expected: 2,
            got: 1,
            ..
        })
    ));
    let p = [Pixel::new(0.0, 0.0); 2];
    assert!(matches!(
        t.associate(&[det(0.0, 0.0), det(1.0, 1.0)], &p, None),
        Err(VisionError::TooManyCandidates { got: 2, max: 1 })
    ));
}

/// Counts of one tracker over the constructed sequence.
#[derive(Debug, Default)]
struct Counts {
    wrong: usize,
    right: usize,
    /// Frames from re-emergence to re-acquisition of each dot that was hidden.
    reacquired_after: Vec<Option<usize>>,
}

/// The target slides right at 4 px a frame under a vertical band mask
/// (u in [300, 360]), with a clutter blob just left of the band that appears
/// once the dots went under it: the place where the baseline last saw them.
/// The predicted tracker gets the exact motion with a 1.5 px error.
fn run_clutter_case(gating: Gating, noise_sigma: f64) -> Counts {
    let cam = CameraIntrinsics::default();
    let dots = square_dots();
    let cfg = RenderConfig {
        noise_sigma,
        seed: 3,
        ..RenderConfig::default()
    };
    let mut r = Renderer::new(cam, dots, cfg).unwrap();
    let mut det = Detector::new(640, 480, DetectorConfig::default()).unwrap();
    let mut t = Tracker::new(4, 64, config(gating)).unwrap();
    let z = 0.5;
    let mask = [ImageWindow::new(300.0, 0.0, 360.0, 480.0).unwrap()];
    let mut counts = Counts {
        reacquired_after: vec![None; 4],
        ..Counts::default()
    };
    let mut hidden_since = [None::<usize>; 4];
    let mut emerged = [None::<usize>; 4];
    let radius_px = 0.005 * 800.0 / z;
    for k in 0..80 {
        // target centre from u = 180 to u = 496 px
        let u_c = 180.0 + 4.0 * k as f64;
        let c_m_o =
            Pose::from_vector6(&[(u_c - 320.0) / 800.0 * z, 0.0, z, 0.0, 0.0, 0.0]).unwrap();
        // the blob: 6 px left of the band, at the rows of the dots, from frame 25
        let blobs = [
            Blob {
                centre: Pixel::new(294.0, 240.0 - 80.0),
                radius_px: 4.0,
            },
            Blob {
                centre: Pixel::new(294.0, 240.0 + 80.0),
                radius_px: 4.0,
            },
        ];
        let scene = Scene {
            c_m_o: &c_m_o,
            masks: &mask,
            sheets: &[],
            blobs: if k >= 25 { &blobs } else { &[] },
        };
        r.render(&scene).unwrap();
        let img = r.image();
        let truth: Vec<Pixel> = r
            .rendered_dots()
            .iter()
            .map(|d| d.centre.unwrap())
            .collect();
        let d = det.detect(img).unwrap();
        let predicted: Vec<Pixel> = truth.iter().map(|p| Pixel::new(p.u + 1.5, p.v)).collect();
        let m = if k == 0 {
            t.associate_around(d, &truth).unwrap()
        } else {
            t.associate(d, &predicted, None).unwrap()
        };
        for i in 0..4 {
            // fully visible: the disk is clear of the band
            let visible = truth[i].u + radius_px < 300.0 || truth[i].u - radius_px > 360.0;
            if !visible && hidden_since[i].is_none() {
                hidden_since[i] = Some(k);
            }
            if visible && hidden_since[i].is_some() && emerged[i].is_none() {
                emerged[i] = Some(k);
            }
            if let Some(j) = m[i].detection() {
                if source(&d[j], r.rendered_dots(), radius_px) == Some(i) {
                    counts.right += 1;
                    if let (Some(e), None) = (emerged[i], counts.reacquired_after[i]) {
                        counts.reacquired_after[i] = Some(k - e);
                    }
                } else {
                    counts.wrong += 1;
                }
            }
        }
    }
    counts
}

#[test]
fn clutter_fools_the_baseline_not_the_predicted_gate() {
    for sigma in [0.0, 3.0] {
        let pred = run_clutter_case(Gating::Predicted, sigma);
        let base = run_clutter_case(Gating::LastSeen, sigma);
        println!("noise {sigma}: predicted {pred:?}; last seen {base:?}");
        assert_eq!(pred.wrong, 0, "noise {sigma}: {pred:?}");
        assert!(
            base.wrong > 0,
            "noise {sigma}: the construction must fool the baseline: {base:?}"
        );
        for (i, a) in pred.reacquired_after.iter().enumerate() {
            assert!(
                matches!(a, Some(f) if *f <= 1),
                "noise {sigma}: dot {i} {pred:?}"
            );
        }
        assert!(
            base.reacquired_after.iter().any(Option::is_none),
            "the baseline loses the dots that went under the band: {base:?}"
        );
    }
}
