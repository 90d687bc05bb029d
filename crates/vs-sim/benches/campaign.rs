//! Criterion bench of campaign episodes: `campaign/episode/<strategy>` is one
//! episode of the bundled `paper-conclusion` campaign with one strategy, from
//! its draws to its row (scenario built, simulation built, run recorded,
//! outage statistics); `campaign/episode/all` is the same episode with every
//! strategy; `campaign/thousand_frames` is one episode forced to run exactly
//! 1000 frames (the performance target's unit of work).

// Bench fixtures are built from known-good inputs: a failure is a bug to see at once.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::PathBuf;
use vs_sim::campaign::{Campaign, CampaignSpec};

fn bundled(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/campaigns")).join(format!("{name}.toml"))
}

fn campaign_with(name: &str, strategies: &[&str]) -> Campaign {
    let path = bundled(name);
    let (mut spec, base, base_path) = CampaignSpec::from_file(&path).expect("bundled");
    if !strategies.is_empty() {
        spec.strategies = strategies.iter().map(|s| s.to_string()).collect();
        spec.comparisons.clear();
    }
    Campaign::new(spec, base, base_path, &path).expect("valid")
}

fn bench_campaign(c: &mut Criterion) {
    let mut g = c.benchmark_group("campaign");
    // episode 3 of the bundled campaign: a reduced window and a full occlusion
    for s in vs_sim::campaign::Strategy::ALL.map(|s| s.name()) {
        let camp = campaign_with("paper-conclusion", &[&s]);
        g.bench_function(format!("episode/{s}"), |b| {
            b.iter(|| black_box(camp.run_episode(black_box(3)).expect("runs")))
        });
    }
    let all = campaign_with("paper-conclusion", &[]);
    g.bench_function("episode/all", |b| {
        b.iter(|| black_box(all.run_episode(black_box(3)).expect("runs")))
    });
    let perf = campaign_with("perf-10k", &[]);
    assert_eq!(perf.run_episode(0).expect("runs")[0].frames, 1000);
    g.bench_function("thousand_frames", |b| {
        b.iter(|| black_box(perf.run_episode(black_box(0)).expect("runs")))
    });
    g.finish();
}

criterion_group!(benches, bench_campaign);
criterion_main!(benches);
