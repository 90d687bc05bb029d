//! The pose filter in a scenario: the default scheme, its `[filter]` table
//! (refused where it would be ignored, every bad value named by its key),
//! its columns in `log.csv` and its account in the summary.

// Fixtures are built from the bundled scenarios: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use vs_sim::bundled::load_scenario;
use vs_sim::{Scenario, SimError, Simulation};

/// The bundled free-flying reference with its `[scheme]` table removed.
fn without_scheme() -> String {
    let (scn, _) = load_scenario("free-a-reference").unwrap();
    let mut table = toml::Table::try_from(&scn).unwrap();
    assert!(table.remove("scheme").is_some());
    toml::to_string(&table).unwrap()
}

#[test]
fn the_default_scheme_is_the_filter_and_it_reports() {
    let path = Path::new("mem.toml");
    let scn = Scenario::from_str_at(&without_scheme(), path).unwrap();
    assert_eq!(scn.scheme, vs_predict::Scheme::POSE_PRED_FILTER_CORR);
    let sim = Simulation::new(&scn, path).unwrap();
    let run = sim.run(true).unwrap();
    assert!(run.summary.converged, "{:?}", run.summary.outcome);
    assert_eq!(run.summary.scheme, "pose_pred_filter_corr");
    assert_eq!(run.summary.correction, "filter");
    assert_eq!(run.summary.features_seen, 4);
    let f = run.summary.filter.expect("the filter's summary");
    // four points from the first frame: the pose is known after it
    assert_eq!(f.observable_at, Some(0));
    assert!(f.nees_inside_99 > 0.9, "{f:?}");
    let header = run.log.header();
    assert_eq!(
        &header[header.len() - 4..],
        ["sigma_t", "sigma_r", "known", "nees"]
    );
    let last = run.log.frames.last().unwrap().filter.unwrap();
    assert_eq!(last.known, 6);
    // the covariance shrank from the prior's 0.5 m and 0.5 rad per axis
    // (0.87 over three axes) to the level the default twist noise of 0.05
    // per axis keeps it at: millimetres and about a degree
    assert!(last.sigma_t < 0.01 && last.sigma_r < 0.05, "{last:?}");
}

#[test]
fn a_filter_table_is_read_only_with_the_filter() {
    let path = Path::new("mem.toml");
    let (scn, _) = load_scenario("free-a-reference").unwrap();
    let text = format!(
        "{}\n[filter]\nprior_translation = 0.2\n",
        toml::to_string(&scn).unwrap()
    );
    let scn = Scenario::from_str_at(&text, path).unwrap();
    match scn.check_stand_alone(path) {
        Err(SimError::Invalid { key, .. }) => assert_eq!(key, "filter"),
        other => panic!("{other:?}"),
    }
    for (line, key) in [
        ("prior_translation = -0.2", "filter.prior_translation"),
        ("angular_sigma = nan", "filter.angular_sigma"),
        ("gate = 1.5", "filter.gate"),
        ("lost_after = 0", "filter.lost_after"),
        ("known_below = 1.0", "filter.known_below"),
        ("pixel_sigma = 0.0", "filter.pixel_sigma"),
    ] {
        let text = format!("{}\n[filter]\n{line}\n", without_scheme());
        match Scenario::from_str_at(&text, path) {
            Err(SimError::Invalid { key: k, .. }) => assert_eq!(k, key, "{line}"),
            other => panic!("{line}: {other:?}"),
        }
    }
    let text = format!("{}\n[filter]\nrobust = \"cauchy\"\n", without_scheme());
    assert!(Scenario::from_str_at(&text, path).is_err());
    let text = format!("{}\n[filter]\ngain = 1\n", without_scheme());
    let e = Scenario::from_str_at(&text, path).unwrap_err().to_string();
    assert!(e.contains("gain"), "{e}");
}
