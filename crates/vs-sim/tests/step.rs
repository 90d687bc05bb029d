//! The per-frame step of a simulation: stepping by hand is the run, the
//! end is final, a run's data belongs to its simulation, and a frame of the
//! analytic loop allocates nothing once the run's buffers are warm (a
//! counting global allocator watches the test thread).

// Fixtures are built from the bundled scenarios: a failure is a bug of the test itself.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vs_sim::bundled::load_scenario;
use vs_sim::{FrameRecord, SimError, Simulation, SimulationData};

#[global_allocator]
static GLOBAL: vs_testkit::CountingAllocator = vs_testkit::CountingAllocator;

#[test]
fn stepping_by_hand_is_the_run() {
    for name in [
        "free-b-fov-image-correction",
        "paper-b-sheet",
        "paper-c-eye-to-hand-grasp",
    ] {
        let (scn, path) = load_scenario(name).unwrap();
        let sim = Simulation::new(&scn, &path).unwrap();
        let run = sim.run(true).unwrap();
        let mut data = SimulationData::new(&sim).unwrap();
        let mut frames: Vec<FrameRecord> = Vec::new();
        while let Some(f) = sim.step(&mut data).unwrap() {
            assert_eq!(f.k, frames.len(), "{name}");
            frames.push(f.clone());
        }
        assert!(
            data.is_finished() && data.frames() == frames.len(),
            "{name}"
        );
        // the end is final: no more frames, nothing changes
        assert!(sim.step(&mut data).unwrap().is_none(), "{name}");
        let out = sim.finish(data).unwrap();
        // the same loop on the same seed: the same numbers to the bit (the
        // Debug text of an f64 is its shortest round-trip decimal, so equal
        // texts are equal values, -0 and NaN included)
        assert_eq!(
            format!("{frames:?}"),
            format!("{:?}", run.log.frames),
            "{name}"
        );
        assert_eq!(
            serde_json::to_string(&out.summary).unwrap(),
            serde_json::to_string(&run.summary).unwrap(),
            "{name}"
        );
        assert_eq!(out.log.overlays.len(), run.log.overlays.len(), "{name}");
    }
}

#[test]
fn a_runs_data_belongs_to_its_simulation() {
    let (scn, path) = load_scenario("free-a-reference").unwrap();
    let a = Simulation::new(&scn, &path).unwrap();
    let b = Simulation::new(&scn, &path).unwrap();
    let mut data = SimulationData::new(&a).unwrap();
    assert!(matches!(
        b.step(&mut data),
        Err(SimError::ForeignData { simulation }) if simulation == "free-a-reference"
    ));
    // refused before anything moved: the run starts at frame 0 on its own
    assert_eq!(a.step(&mut data).unwrap().map(|f| f.k), Some(0));
    assert!(matches!(b.finish(data), Err(SimError::ForeignData { .. })));
}

#[test]
fn a_run_cut_short_is_judged_where_it_stands() {
    let (scn, path) = load_scenario("free-a-reference").unwrap();
    let sim = Simulation::new(&scn, &path).unwrap();
    let mut data = SimulationData::new(&sim).unwrap();
    for _ in 0..10 {
        assert!(sim.step(&mut data).unwrap().is_some());
    }
    assert!(!data.is_finished());
    let out = sim.finish(data).unwrap();
    assert_eq!(out.summary.frames, 10);
    assert!(matches!(
        out.summary.outcome,
        vs_sim::RunOutcome::IterationLimit
    ));
}

#[test]
fn a_frame_allocates_nothing() {
    for (name, noisy, filter) in [
        ("free-b-fov-pose-correction", false, false),
        ("free-b-fov-pose-correction", true, false),
        ("free-b-fov-pose-correction", true, true),
        ("free-a-reference", true, false),
        ("paper-b-fov-pose-correction", false, false),
        ("paper-b-fov-pose-correction", false, true),
        ("paper-b-sheet", true, false),
        ("paper-c-eye-to-hand-grasp", false, false),
        ("paper-c-eye-to-hand-grasp", false, true),
    ] {
        let (mut scn, path) = load_scenario(name).unwrap();
        if filter {
            // the filter's step, its per-frame record (covariance, known
            // directions, NEES) and statistics
            scn.scheme = vs_predict::Scheme::POSE_PRED_FILTER_CORR;
        }
        // never converge: every tracked frame runs the whole loop
        scn.stop.eps = 1e-300;
        scn.stop.max_iterations = 1000;
        if noisy {
            scn.noise.pixel_sigma = 0.5;
            scn.noise.velocity_sigma = 1e-3;
            scn.visibility.dropout = 0.1;
        }
        let sim = Simulation::new(&scn, &path).unwrap();
        let mut data = SimulationData::new(&sim).unwrap();
        // warm: the first frames size what grows once (the sheet's outline
        // is kept on the frame it is first seen, before t = 9 s at 25 Hz)
        let warm = if name == "paper-b-sheet" { 240 } else { 2 };
        for _ in 0..warm {
            assert!(sim.step(&mut data).unwrap().is_some(), "{name}");
        }
        let tracking = vs_testkit::track();
        let mut checksum = 0.0;
        let mut stepped = 0;
        while let Some(f) = sim.step(&mut data).unwrap() {
            checksum += f.err_norm;
            stepped += 1;
            if stepped == 400 {
                break;
            }
        }
        let allocations = tracking.count();
        drop(tracking);
        assert!(checksum.is_finite() && stepped == 400, "{name}: {stepped}");
        assert_eq!(
            allocations, 0,
            "{name}: {allocations} allocations in {stepped} frames"
        );
    }
}

/// With the predictive controller, the only allocations of a frame are
/// clarabel's buffers of its QP solve (vs-mpc `tests/alloc.rs` bounds them
/// at 2 per QP, docs/vs-mpc.md); the loop around it adds none.
#[test]
fn an_mpc_frame_allocates_only_the_qp_solvers_buffers() {
    for name in ["mpc-b-free", "mpc-b-eye-in-hand"] {
        let (mut scn, path) = load_scenario(name).unwrap();
        scn.stop.eps = 1e-300;
        scn.stop.max_iterations = 1000;
        let sim = Simulation::new(&scn, &path).unwrap();
        let mut data = SimulationData::new(&sim).unwrap();
        for _ in 0..2 {
            assert!(sim.step(&mut data).unwrap().is_some(), "{name}");
        }
        let tracking = vs_testkit::track();
        let mut stepped = 0;
        while sim.step(&mut data).unwrap().is_some() {
            stepped += 1;
            if stepped == 200 {
                break;
            }
        }
        let allocations = tracking.count();
        drop(tracking);
        let out = sim.finish(data).unwrap();
        let solved = out.mpc.map_or(0, |m| m.solved_frames);
        // the free camera's MPC reaches `s*` to the last bit (the error 0,
        // below any eps) in about 120 frames: at least 100 frames are counted,
        // each one a solved MPC frame
        assert!(
            stepped >= 100 && solved >= stepped,
            "{name}: {stepped} frames, {solved} solved ({:?})",
            out.summary.outcome
        );
        assert!(
            allocations <= 2 * stepped,
            "{name}: {allocations} allocations in {stepped} frames"
        );
    }
}
