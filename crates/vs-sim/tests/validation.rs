//! Invalid scenario and campaign values are refused before anything runs, the
//! error naming the file and the key (and the line for the format's errors);
//! accepted scenarios give finite summaries. The inputs are the reproducers of
//! silently accepted values and of NaN in "successful" runs.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use proptest::prelude::*;
use std::path::Path;
use vs_sim::campaign::CampaignSpec;
use vs_sim::{Scenario, Simulation};

const GOOD: &str = r#"
[target]
points = [[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]
c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]
model_c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]
[[task]]
desired_c_m_o = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
[scheme]
prediction = { pose = "exact" }
correction = { image_pose = {} }
[stop]
eps = 1e-4
max_iterations = 300
"#;

fn parse(text: &str) -> Result<Scenario, String> {
    Scenario::from_str_at(text, Path::new("s.toml")).map_err(|e| e.to_string())
}

/// Each mutation of the good file is refused, naming the file and the key.
#[test]
fn invalid_scenarios_are_refused_by_key() {
    assert!(parse(GOOD).is_ok());
    let with = |extra: &str| format!("{GOOD}\n{extra}");
    let cases: Vec<(String, &str)> = vec![
        // lengths
        (GOOD.replace("0.6, 0.0, 0.0, 0.1]\nmodel", "0.6, 0.0, 0.0, 0.1, 9.0]\nmodel"), "c_m_o"),
        (GOOD.replace("[-0.05, -0.05, 0.0]", "[-0.05, -0.05, 0.0, 1.0]"), "points"),
        (GOOD.replace("[-0.05, -0.05, 0.0]", "[-0.05, -0.05]"), "points"),
        // magnitudes
        (GOOD.replace("0.6, 0.0, 0.0, 0.1]\nmodel", "0.6, 1e300, 0.0, 0.1]\nmodel"), "target.c_m_o"),
        (GOOD.replace("desired_c_m_o = [0.0, 0.0, 0.5", "desired_c_m_o = [0.0, 0.0, 1e9"), "task[0].desired_c_m_o[2]"),
        (with("period = 1e300").replace("\nperiod = 1e300", "").replacen("[target]", "period = 1e300\n[target]", 1), "period"),
        (with("[noise]\npixel_sigma = 1e300"), "noise.pixel_sigma"),
        (with("[noise]\nvelocity_sigma = 1e300"), "noise.velocity_sigma"),
        (with("[calibration]\nprincipal_point_px = 1e300"), "calibration.principal_point_px"),
        (with("[calibration]\ne_m_o = { translation = 1e300 }"), "calibration.e_m_o.translation"),
        (with("[calibration]\nfocal_relative = 1e300"), "calibration.focal_relative"),
        (GOOD.replacen("[target]", "[camera]\npx = 800.0\npy = 800.0\nu0 = 320.0\nv0 = 240.0\nwidth = 100000\nheight = 100000\n[target]", 1)
            + "[measurement]\nmode = \"rendered\"\n", "camera.width"),
        // windows
        (with("[visibility]\nwindow = { u_min = 400.0, v_min = 0.0, u_max = 200.0, v_max = 480.0 }"), "visibility.window"),
        (with("[visibility]\nwindow = { u_min = 200.0, v_min = 0.0, u_max = 200.0, v_max = 480.0 }"), "visibility.window"),
        (with("[visibility]\nwindow = { u_min = nan, v_min = 0.0, u_max = 200.0, v_max = 480.0 }"), "visibility.window"),
        (with("[visibility]\nwindow = { u_min = 1000.0, v_min = 0.0, u_max = 2000.0, v_max = 480.0 }"), "visibility.window"),
        (with("[visibility]\nwindow_normalized = [0.1, 0.1, 0.1]"), "window_normalized"),
        // sheets
        (with("[[visibility.sheet]]\ncentre = [nan, 0.0, 0.3]\nhalf_u = [0.1, 0.0, 0.0]\nhalf_v = [0.0, 0.1, 0.0]"), "visibility.sheet[0].centre"),
        (with("[[visibility.sheet]]\ncentre = [0.0, 0.0, 0.3]\nhalf_u = [inf, 0.0, 0.0]\nhalf_v = [0.0, 0.1, 0.0]"), "visibility.sheet[0].half_u"),
        (with("[[visibility.sheet]]\ncentre = [0.0, 0.0, 0.3]\nhalf_u = [0.0, 0.0, 0.0]\nhalf_v = [0.0, 0.1, 0.0]"), "visibility.sheet[0].half_u"),
        (with("[[visibility.sheet]]\ncentre = [0.0, 0.0, 0.3]\nhalf_u = [0.1, 0.0, 0.0]\nhalf_v = [0.2, 0.0, 0.0]"), "visibility.sheet[0].half_v"),
        (with("[[visibility.sheet]]\ncentre = [0.0, 0.0, 0.3]\nhalf_u = [0.1, 0.0, 0.0]\nhalf_v = [0.0, 0.1, 0.0]\nt_start = nan"), "visibility.sheet[0].t_start"),
        (with("[[visibility.sheet]]\ncentre = [0.0, 0.0, 0.3]\nhalf_u = [0.1, 0.0, 0.0]\nhalf_v = [0.0, 0.1, 0.0]\nt_start = 2.0\nt_end = 1.0"), "visibility.sheet[0].t_end"),
        // occluder times
        (with("[[visibility.occluder]]\nrect = { u_min = 0.0, v_min = 0.0, u_max = 100.0, v_max = 100.0 }\nt_start = nan"), "visibility.occluder[0].t_start"),
        (with("[[visibility.occluder]]\nrect = { u_min = 0.0, v_min = 0.0, u_max = 100.0, v_max = 100.0 }\nt_start = 3.0\nt_end = 1.0"), "visibility.occluder[0].t_end"),
        (with("[[visibility.occluder]]\nrect = { u_min = 0.0, v_min = 0.0, u_max = 100.0, v_max = 100.0 }\nt_end = nan"), "visibility.occluder[0].t_end"),
        // a free-flying rig with a robot
        (with("[rig]\nkind = \"free_flying\"\nrobot = \"ur5\""), "robot"),
        // bounds on what allocates or loops
        (GOOD.replace("max_iterations = 300", "max_iterations = 10000000"), "stop.max_iterations"),
        (GOOD.replace("correction = { image_pose = {} }", "correction = { image_pose = { iterations = 1000000000 } }"), "scheme.correction"),
    ];
    for (text, key) in cases {
        let err = parse(&text).expect_err(key);
        assert!(err.contains("s.toml") && err.contains(key), "{key}: {err}");
    }
}

/// Format errors (lengths, a robot beside `free_flying`) carry the line.
#[test]
fn length_errors_name_the_line() {
    let err =
        parse(&GOOD.replace("[-0.05, -0.05, 0.0]", "[-0.05, -0.05, 0.0, 1.0]")).expect_err("4");
    assert!(err.contains("line 3") && err.contains("exactly 3"), "{err}");
    let err = parse(&format!(
        "{GOOD}\n[rig]\nkind = \"free_flying\"\nrobot = \"ur5\""
    ))
    .expect_err("rig");
    assert!(err.contains("line") && err.contains("free_flying"), "{err}");
}

/// `check` (the library's `check_start`) refuses a model behind the camera,
/// which `run` would refuse at its first frame, naming the file and key.
#[test]
fn a_model_behind_the_camera_is_refused_before_running() {
    let text = GOOD.replace(
        "model_c_m_o = [0.0, 0.0, 0.6,",
        "model_c_m_o = [0.0, 0.0, -0.6,",
    );
    let scn = parse(&text).expect("the format is valid");
    let sim = Simulation::new(&scn, Path::new("s.toml")).expect("builds");
    let err = sim
        .check_start(Path::new("s.toml"))
        .expect_err("behind")
        .to_string();
    assert!(
        err.contains("s.toml") && err.contains("target.model_c_m_o"),
        "{err}"
    );
}

/// A 3-element campaign range and unbounded sizes are refused by key.
#[test]
fn invalid_campaigns_are_refused_by_key() {
    let base = "base = \"b.toml\"\nseed = 1\nstrategies = [\"drop\"]\n";
    for (extra, key) in [
        ("episodes = 9223372036854775807", "episodes"),
        ("episodes = 1000000000000", "episodes"),
        ("episodes = 2\nduration_bins = 1000000000", "duration_bins"),
        ("episodes = 2\nmax_frames = 10000000", "max_frames"),
        (
            "episodes = 2\n[vvs]\niterations = 1000000000",
            "vvs.iterations",
        ),
        (
            "episodes = 2\n[model]\ntranslation = [0.0, 0.1, 0.2]",
            "translation",
        ),
        (
            "episodes = 2\n[noise]\npixel_sigma = [0.0, 1e300]",
            "noise.pixel_sigma",
        ),
        ("episodes = 2\nname = \"../up\"", "name"),
    ] {
        let err = CampaignSpec::from_str_at(&format!("{base}{extra}"), Path::new("c.toml"))
            .expect_err(key)
            .to_string();
        assert!(err.contains("c.toml") && err.contains(key), "{key}: {err}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Every accepted scenario's summary holds finite numbers or an explicit
    /// absence: random poses of the target (some ending with points behind
    /// the camera), drop-outs up to 1 and noise.
    #[test]
    fn summaries_are_finite_or_absent(
        tz in 0.3..2.0f64, tx in -0.3..0.3f64, rz in -3.0..3.0f64,
        mz in 0.2..3.0f64, dropout in 0.0..=1.0f64, sigma in 0.0..5.0f64,
        pred in 0usize..3,
    ) {
        let prediction = ["\"image\"", "{ pose = \"exact\" }", "{ pose = \"euler\" }"][pred];
        let text = format!(
            "{}\n[visibility]\ndropout = {dropout}\n[noise]\npixel_sigma = {sigma}\n",
            GOOD.replace("c_m_o = [0.0, 0.0, 0.6, 0.0, 0.0, 0.1]\nmodel", &format!("c_m_o = [{tx}, 0.0, {tz}, 0.0, 0.0, {rz}]\nmodel"))
                .replace("model_c_m_o = [0.0, 0.0, 0.6,", &format!("model_c_m_o = [0.0, 0.0, {mz},"))
                .replace("prediction = { pose = \"exact\" }", &format!("prediction = {prediction}"))
        );
        let scn = parse(&text).map_err(TestCaseError::fail)?;
        let sim = Simulation::new(&scn, Path::new("p.toml")).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let out = sim.run(false).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let s = &out.summary;
        for (k, v) in [
            ("final_error", Some(s.final_error)),
            ("final_true_error", s.final_true_error),
            ("final_pose_error_m", Some(s.final_pose_error_m)),
            ("final_pose_error_rad", Some(s.final_pose_error_rad)),
            ("final_depth_error_m", Some(s.final_depth_error_m)),
            ("max_prediction_error_px", s.max_prediction_error_px),
            ("prediction_rmse_px", s.prediction_rmse_px),
        ] {
            prop_assert!(v.is_none_or(f64::is_finite), "{k} = {v:?} ({:?})", s.outcome);
        }
        let json = serde_json::to_string(s).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(!json.contains("NaN") && !json.contains("inf"), "{json}");
    }
}

/// A scenario whose robot is a URDF nested 20,000 elements deep (which
/// overflowed the stack inside the URDF parser) is refused when the
/// simulation is built, the error naming the URDF file and the key; this test
/// thread's 2 MiB stack would have overflowed had the file reached the parser.
#[test]
fn a_deeply_nested_urdf_is_refused_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("vs-sim-deep-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut urdf = String::from("<robot name=\"r\">");
    urdf.push_str(&"<link name=\"a\">".repeat(20_000));
    urdf.push_str(&"</link>".repeat(20_000));
    urdf.push_str("</robot>");
    std::fs::write(dir.join("deep.urdf"), urdf).unwrap();
    let text = format!(
        "{GOOD}\n[rig]\nkind = \"eye_in_hand\"\nrobot = \"deep.urdf\"\nbase_link = \"a\"\ntip_link = \"a\"\nq0 = []\ne_m_c = [0.0, 0.0, 0.05, 0.0, 0.0, 0.0]\n"
    );
    let path = dir.join("s.toml");
    std::fs::write(&path, &text).unwrap();
    let result = Scenario::from_file(&path).and_then(|(scn, p)| Simulation::new(&scn, &p));
    let Err(e) = result else {
        panic!("a 20,000-deep URDF is accepted");
    };
    let e = e.to_string();
    assert!(e.contains("deep.urdf") && e.contains("rig.robot"), "{e}");
    assert!(e.contains("nested more than 64"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `expect`: one outcome label or a list of them; an unknown label, an empty
/// list, a repeat or a value of another type is refused naming the file and
/// the key.
#[test]
fn expect_takes_outcome_labels() {
    let scn = parse(GOOD).expect("good");
    assert_eq!(
        (scn.expect.clone(), scn.expected()),
        (None, vec!["converged".to_string()])
    );
    let scn = parse(&format!("expect = \"diverged\"\n{GOOD}")).expect("one label");
    assert_eq!(scn.expected(), ["diverged"]);
    let scn = parse(&format!(
        "expect = [\"iteration_limit\", \"failed\"]\n{GOOD}"
    ))
    .expect("list");
    assert_eq!(scn.expected(), ["iteration_limit", "failed"]);
    for (head, key, what) in [
        (
            "expect = \"convergd\"",
            "expect",
            "unknown outcome `convergd`",
        ),
        (
            "expect = [\"failed\", \"divergd\"]",
            "expect[1]",
            "unknown outcome `divergd`",
        ),
        ("expect = []", "expect", "empty list"),
        (
            "expect = [\"failed\", \"failed\"]",
            "expect[1]",
            "listed twice",
        ),
        ("expect = 3", "expect", "an outcome label or a list"),
    ] {
        let err = parse(&format!("{head}\n{GOOD}")).expect_err(head);
        assert!(
            err.contains("s.toml") && err.contains(key) && err.contains(what),
            "{head}: {err}"
        );
    }
    // the unknown label's error lists the labels there are
    let err = parse(&format!("expect = \"convergd\"\n{GOOD}")).expect_err("unknown");
    assert!(
        err.contains("converged, converged_off_target, unconfirmed"),
        "{err}"
    );
}
