//! Comparison campaigns: every strategy over many randomized episodes, in
//! parallel, with a results table and plots (`vs-sim campaign FILE`).
//!
//! A campaign file (TOML, `docs/campaign.md`) names a base scenario and the
//! ranges its episodes are drawn from: initial poses, initial model errors,
//! field-of-view windows, occluders and their duration, pixel, velocity and
//! calibration noise. Every strategy ([`Strategy`]: the four schemes of the
//! paper, iterated VVS correction, the DROP and WEIGHT baselines) runs on the
//! same episodes, so the comparison is paired.
//!
//! Episode `k` draws everything from a ChaCha8 stream keyed by the campaign
//! seed and `k` ([`episode_rng`]), so its rows do not depend on the
//! number of threads nor on the slicing (`--shard i/n`); [`merge`]
//! recombines slices and the aggregate is recomputed from the rows alone.
//!
//! ```no_run
//! use std::path::Path;
//! use vs_sim::campaign::{Campaign, CampaignMeta, RunOptions, write_outputs};
//! # fn main() -> Result<(), vs_sim::SimError> {
//! let campaign = Campaign::from_file(Path::new("crates/vs-sim/campaigns/paper-conclusion.toml"))?;
//! let options = RunOptions { threads: Some(2), ..RunOptions::default() };
//! let rows = campaign.run(&options)?;
//! let meta = CampaignMeta::of(&campaign, options.shard);
//! let agg = write_outputs(Path::new("out"), &meta, &rows, true)?;
//! println!("{}", agg.to_markdown());
//! # Ok(()) }
//! ```

mod aggregate;
mod output;
mod plots;
mod rows;
mod runner;
mod sample;
mod spec;
mod stats;
mod strategy;

pub use aggregate::{Aggregate, Comparison, DurationBin, Rate, Spread, StrategyStats};
pub use output::{CampaignMeta, definition_hash, merge, write_outputs};
pub use rows::{EpisodeRow, read_rows, rows_to_csv};
pub use runner::{Campaign, RunOptions, Shard};
pub use sample::{
    Episode, MODEL_MIN_DEPTH, Occlusion, Side, episode_rng, episode_scenario, sample_episode,
    window_holds_goal,
};
pub use spec::{
    CampaignSpec, CompareSpec, Coverage, ModelErrorSpec, NoiseRangeSpec, OcclusionSpec,
    PoseRangeSpec, Range, Subset, SuccessSpec, WindowSpec,
};
pub use strategy::{Strategy, StrategyScheme, VvsSpec};

use crate::error::SimError;
use std::path::{Path, PathBuf};

/// The default output directory of a campaign: `vs-sim-out/campaign-<name>`,
/// with `-shard-<i>-of-<n>` for a slice.
pub(crate) fn default_out_dir(name: &str, shard: Shard) -> PathBuf {
    let mut dir = format!("campaign-{name}");
    if shard.count > 1 {
        dir.push_str(&format!("-shard-{}-of-{}", shard.index, shard.count));
    }
    Path::new("vs-sim-out").join(dir)
}

/// `vs-sim campaign FILE|NAME`: runs the campaign (or one slice), writes its
/// outputs into `out` (default [`default_out_dir`]), and returns the aggregate
/// and the directory.
pub(crate) fn run_command(
    campaign: &Campaign,
    out: Option<&Path>,
    options: &RunOptions,
    plots: bool,
) -> Result<(Aggregate, PathBuf), SimError> {
    let dir = out.map_or_else(
        || default_out_dir(&campaign.name, options.shard),
        Path::to_path_buf,
    );
    // refused before the episodes run, not after
    crate::campaign::output::check_output_dir(&dir)?;
    let rows = campaign.run(options)?;
    let meta = CampaignMeta::of(campaign, options.shard);
    let agg = write_outputs(&dir, &meta, &rows, plots)?;
    Ok((agg, dir))
}

/// `vs-sim merge FILE...`: combines shards ([`merge`]) and writes the whole
/// campaign's outputs into `out` (default [`default_out_dir`]).
pub(crate) fn merge_command(
    inputs: &[PathBuf],
    out: Option<&Path>,
    plots: bool,
) -> Result<(Aggregate, PathBuf), SimError> {
    let (meta, rows) = merge(inputs)?;
    let dir = out.map_or_else(
        || default_out_dir(&meta.name, Shard::ALL),
        Path::to_path_buf,
    );
    refuse_out_onto_input(&dir, inputs)?;
    crate::campaign::output::check_output_dir(&dir)?;
    let agg = write_outputs(&dir, &meta, &rows, plots)?;
    Ok((agg, dir))
}

/// `merge --out DIR` must not write into one of its inputs: its
/// `episodes.csv` and `campaign.json` would be replaced by the merged ones.
fn refuse_out_onto_input(dir: &Path, inputs: &[PathBuf]) -> Result<(), SimError> {
    let Ok(out) = dir.canonicalize() else {
        // `dir` does not exist yet: it is none of the (existing) inputs
        return Ok(());
    };
    for input in inputs {
        let input_dir = if input.is_dir() {
            input.clone()
        } else {
            input
                .parent()
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
        };
        let input_dir = if input_dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            input_dir
        };
        if input_dir.canonicalize().is_ok_and(|d| d == out) {
            return Err(SimError::Invalid {
                path: input.clone(),
                key: "--out".to_string(),
                reason: format!(
                    "{} is this input's directory: merging into it would overwrite the \
                     shard; choose another --out",
                    dir.display()
                ),
            });
        }
    }
    Ok(())
}

/// The arguments of `vs-sim campaign`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CampaignArgs<'a> {
    /// A campaign file, or the name of a bundled campaign.
    pub campaign: &'a Path,
    /// `--episodes`: replaces the file's `episodes`.
    pub episodes: Option<usize>,
    /// `--seed`: replaces the file's `seed`.
    pub seed: Option<u64>,
    /// `--shard i/n`.
    pub shard: Option<&'a str>,
    /// `--threads`.
    pub threads: Option<usize>,
}

/// The `campaign` subcommand: reads the campaign ([`Campaign::resolve`]),
/// parses `--shard`, runs, prints the table (unless `quiet`) and where the
/// outputs are (`out`, default [`default_out_dir`]).
pub(crate) fn cli_campaign(
    args: &CampaignArgs<'_>,
    out: Option<&Path>,
    quiet: bool,
    plots: bool,
) -> Result<(), SimError> {
    let shard = args.shard.map_or(Ok(Shard::ALL), Shard::parse)?;
    let threads = args.threads;
    if let Some(n) = threads.filter(|n| !(1..=crate::scenario::limits::MAX_THREADS).contains(n)) {
        return Err(SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: "--threads".to_string(),
            reason: format!(
                "{n} (must be >= 1 and <= {}: more threads than cores only add \
                 switching)",
                crate::scenario::limits::MAX_THREADS
            ),
        });
    }
    let options = RunOptions {
        threads,
        shard,
        progress: !quiet,
    };
    if args.episodes == Some(0) {
        return Err(SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: "--episodes".to_string(),
            reason: "0 (must be >= 1)".to_string(),
        });
    }
    let campaign = Campaign::resolve(args.campaign, args.episodes, args.seed)?;
    let (agg, dir) = run_command(&campaign, out, &options, plots)?;
    if !quiet {
        println!("{}", agg.to_markdown());
        println!("outputs in {}", dir.display());
    }
    Ok(())
}

/// The `merge` subcommand: combines the shards, prints the table (unless
/// `quiet`) and where the outputs are.
pub(crate) fn cli_merge(
    inputs: &[PathBuf],
    out: Option<&Path>,
    quiet: bool,
    plots: bool,
) -> Result<(), SimError> {
    let (agg, dir) = merge_command(inputs, out, plots)?;
    if !quiet {
        println!("{}", agg.to_markdown());
        println!("outputs in {}", dir.display());
    }
    Ok(())
}
