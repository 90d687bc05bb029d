//! Criterion bench of whole episodes without file output: `episode/<scenario>`
//! runs 1000 frames (the stop rule is set to exactly 1000 iterations).

// Bench fixtures are built from known-good inputs: a failure is a bug to see at once.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vs_sim::bundled::source_path as bundled_path;
use vs_sim::{Scenario, Simulation};

fn thousand_frames(name: &str) -> (Scenario, std::path::PathBuf) {
    let (mut scn, path) = Scenario::from_file(&bundled_path(name)).expect("bundled");
    // never converge, stop at exactly 1000 frames
    scn.stop.eps = 1e-300;
    scn.stop.max_iterations = 1000;
    (scn, path)
}

fn bench_episode(c: &mut Criterion) {
    let mut g = c.benchmark_group("episode");
    for name in [
        "paper-b-fov-pose-correction",
        "free-b-fov-pose-correction",
        "paper-c-eye-to-hand-grasp",
    ] {
        let (scn, path) = thousand_frames(name);
        // the model (URDF parsed, tasks and pseudo-inverses built) is set up once,
        // outside the timed loop; each iteration runs a fresh episode from it
        let sim = Simulation::new(&scn, &path).expect("builds");
        assert_eq!(sim.run(false).expect("runs").summary.frames, 1000, "{name}");
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    black_box(&sim)
                        .run(false)
                        .expect("runs")
                        .summary
                        .final_error,
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_episode);
criterion_main!(benches);
