//! Running a campaign: episodes in parallel on an explicit rayon pool, one
//! slice of them with `--shard`, every strategy on each episode, a progress bar
//! with its ETA.

use crate::campaign::rows::{EpisodeRow, OutageCounter, OutageStats};
use crate::campaign::sample::{episode_scenario, sample_episode};
use crate::campaign::spec::CampaignSpec;
use crate::campaign::strategy::Strategy;
use crate::error::SimError;
use crate::record::log::RunSummary;
use crate::scenario::Scenario;
use crate::scenario::limits::MAX_THREADS;
use crate::sim::Simulation;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// One slice of a campaign: the episodes `k` with `k % count == index - 1`
/// (1-based `index`, as `--shard 1/2`, `--shard 2/2`). Round-robin slices
/// balance long and short episodes across machines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1-based slice number, `1..=count`.
    pub index: usize,
    /// Number of slices (>= 1).
    pub count: usize,
}

impl Shard {
    /// The whole campaign.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parses `i/n` (`1 <= i <= n`).
    ///
    /// # Errors
    ///
    /// [`SimError::Invalid`] naming `--shard` and the text.
    pub fn parse(text: &str) -> Result<Shard, SimError> {
        let bad = || SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: "--shard".to_string(),
            reason: format!("`{text}` (expected i/n with 1 <= i <= n, e.g. 1/4)"),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The episodes of this slice among `episodes`, in order (an iterator:
    /// nothing is materialised).
    pub fn episodes(&self, episodes: usize) -> impl Iterator<Item = usize> + Clone + use<> {
        (self.index - 1..episodes).step_by(self.count)
    }

    /// How many episodes of `episodes` this slice holds.
    pub fn len(&self, episodes: usize) -> usize {
        episodes.saturating_sub(self.index - 1).div_ceil(self.count)
    }

    /// The `j`-th episode of this slice.
    fn nth(&self, j: usize) -> usize {
        self.index - 1 + j * self.count
    }
}

/// How to run: threads, slice, progress bar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunOptions {
    /// Worker threads (>= 1); `None`: rayon's default (one per core).
    pub threads: Option<usize>,
    /// The slice to run.
    pub shard: Shard,
    /// Draw a progress bar with the ETA on stderr.
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            threads: None,
            shard: Shard::ALL,
            progress: false,
        }
    }
}

/// A campaign read and ready to run.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The campaign's name.
    pub name: String,
    /// The spec.
    pub spec: CampaignSpec,
    /// The base scenario.
    pub base: Scenario,
    /// The base scenario's path (anchors its relative URDF paths).
    pub base_path: PathBuf,
    /// The campaign file's path (names it in errors).
    pub path: PathBuf,
    strategies: Vec<Strategy>,
}

impl Campaign {
    /// Reads a campaign file and its base scenario, validates both, and builds
    /// the first episode's simulation once so that a bad base fails here, before
    /// anything runs.
    pub fn from_file(path: &Path) -> Result<Campaign, SimError> {
        let (spec, base, base_path) = CampaignSpec::from_file(path)?;
        Self::new(spec, base, base_path, path)
    }

    /// A campaign file when `arg` is one, else the bundled campaign of that
    /// name (its `base` is the bundled scenario of the same file name);
    /// `episodes` and `seed`, when given, replace the file's.
    ///
    /// # Errors
    ///
    /// As [`Self::from_file`]; [`SimError::Invalid`] when `arg` is neither a
    /// file nor a bundled name (the message lists the bundled ones).
    pub fn resolve(
        arg: &Path,
        episodes: Option<usize>,
        seed: Option<u64>,
    ) -> Result<Campaign, SimError> {
        let (mut spec, base, base_path, path) = if arg.is_file() {
            let (spec, base, base_path) = CampaignSpec::from_file(arg)?;
            (spec, base, base_path, arg.to_path_buf())
        } else if let Some(file) = arg.to_str().and_then(crate::scenario::bundled::campaign) {
            let path = file.path();
            let spec = CampaignSpec::from_str_at(file.text, &path)?;
            let stem = Path::new(&spec.base)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let (base, base_path) =
                crate::scenario::bundled::load_scenario(&stem).map_err(|e| SimError::Invalid {
                    path: path.clone(),
                    key: "base".to_string(),
                    reason: e.to_string(),
                })?;
            spec.validate_with_base(&base, &path)?;
            (spec, base, base_path, path)
        } else if arg.components().count() > 1 || arg.extension().is_some() {
            // looks like a path: the file's own error names it
            let (spec, base, base_path) = CampaignSpec::from_file(arg)?;
            (spec, base, base_path, arg.to_path_buf())
        } else {
            return Err(crate::scenario::bundled::unknown(
                &arg.to_string_lossy(),
                "campaign",
                &crate::scenario::bundled::CAMPAIGNS,
            ));
        };
        if let Some(n) = episodes {
            spec.episodes = n;
        }
        if let Some(s) = seed {
            spec.seed = s;
        }
        Self::new(spec, base, base_path, &path)
    }

    /// A campaign from its parts (validated as by [`Self::from_file`]).
    pub fn new(
        spec: CampaignSpec,
        base: Scenario,
        base_path: PathBuf,
        path: &Path,
    ) -> Result<Campaign, SimError> {
        spec.validate(path)?;
        spec.validate_with_base(&base, path)?;
        let c = Campaign {
            name: spec.campaign_name(path),
            strategies: spec.parsed_strategies(),
            spec,
            base,
            base_path,
            path: path.to_path_buf(),
        };
        let ep = sample_episode(&c.spec, &c.base, &c.path, 0)?;
        for s in &c.strategies {
            let scn = episode_scenario(&c.spec, &c.base, &c.path, &ep, *s)?;
            Simulation::new(&scn, &c.base_path)?;
        }
        Ok(c)
    }

    /// The strategies, in table order.
    pub fn strategies(&self) -> &[Strategy] {
        &self.strategies
    }

    /// Runs one episode with every strategy: its rows, in strategy order.
    ///
    /// # Errors
    ///
    /// A sampling error (the ranges leave the target out of view) or a
    /// simulation that cannot be built, naming the episode.
    pub fn run_episode(&self, index: usize) -> Result<Vec<EpisodeRow>, SimError> {
        let ep = sample_episode(&self.spec, &self.base, &self.path, index)?;
        let mut rows = Vec::with_capacity(self.strategies.len());
        for s in &self.strategies {
            let scn = episode_scenario(&self.spec, &self.base, &self.path, &ep, *s)?;
            let sim = Simulation::new(&scn, &self.base_path).map_err(|e| SimError::Invalid {
                path: self.path.clone(),
                key: format!("episode {index}, strategy {}", s.name()),
                reason: e.to_string(),
            })?;
            // a run that cannot even start (the estimator refuses its initial
            // model) is a failed row, not the end of the campaign
            // the outage counts come frame by frame: no frame is kept
            let mut counter = OutageCounter::new(sim.camera());
            let (summary, outage) = match sim.run_with(&mut counter) {
                Ok(out) => (out.summary, counter.finish()),
                Err(e) => (failed_summary(&sim, &e), OutageStats::default()),
            };
            rows.push(EpisodeRow::new(
                &ep,
                *s,
                &summary,
                &outage,
                &self.spec.success,
            ));
        }
        Ok(rows)
    }

    /// Runs the slice `options.shard` on `options.threads` threads. The rows
    /// are sorted by episode then strategy order, and depend on nothing but the
    /// campaign (not on the threads or the slicing).
    ///
    /// # Errors
    ///
    /// The first episode error (see [`Self::run_episode`]), or
    /// [`SimError::Invalid`] naming `--threads` when the pool cannot be built.
    pub fn run(&self, options: &RunOptions) -> Result<Vec<EpisodeRow>, SimError> {
        let shard = options.shard;
        let count = shard.len(self.spec.episodes);
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(n) = options.threads {
            if n > MAX_THREADS {
                return Err(SimError::Invalid {
                    path: PathBuf::from("<command line>"),
                    key: "--threads".to_string(),
                    reason: format!("{n} (at most {MAX_THREADS})"),
                });
            }
            builder = builder.num_threads(n.max(1));
        }
        let pool = builder.build().map_err(|e| SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: "--threads".to_string(),
            reason: e.to_string(),
        })?;
        let pb = progress_bar(count, options.progress, &self.name);
        let per_episode: Result<Vec<Vec<EpisodeRow>>, SimError> = pool.install(|| {
            (0..count)
                .into_par_iter()
                .map(|j| {
                    let r = self.run_episode(shard.nth(j));
                    pb.inc(1);
                    r
                })
                .collect()
        });
        pb.finish_and_clear();
        // par_iter().collect() keeps the input order: episodes ascending
        Ok(per_episode?.into_iter().flatten().collect())
    }
}

/// The summary of a run that failed before its first frame: NaN errors.
fn failed_summary(sim: &Simulation, e: &SimError) -> RunSummary {
    RunSummary {
        name: sim.name.clone(),
        scheme: sim.scenario().scheme.name(),
        prediction: String::new(),
        correction: String::new(),
        rig: sim.scenario().rig.kind().to_string(),
        converged: false,
        outcome: crate::record::outcome::RunOutcome::Failed {
            message: e.to_string(),
        },
        expected: sim.scenario().expected(),
        frames: 0,
        final_error: f64::NAN,
        final_true_error: None,
        final_pose_error_m: f64::NAN,
        final_pose_error_rad: f64::NAN,
        max_prediction_error_px: None,
        prediction_rmse_px: None,
        frames_to_converge: None,
        final_depth_error_m: f64::NAN,
        predicted_frames: 0,
        pose_corrected_frames: 0,
        tasks_completed: 0,
        features_seen: 0,
        filter: None,
        vision: None,
    }
}

/// The progress bar: episodes done, elapsed and ETA, on stderr (hidden when
/// `show` is false).
pub fn progress_bar(len: usize, show: bool, name: &str) -> ProgressBar {
    let pb = ProgressBar::new(len as u64);
    pb.set_draw_target(if show {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    if let Ok(style) = ProgressStyle::with_template(
        "{msg} {bar:30} {pos}/{len} episodes [{elapsed_precise} < {eta_precise}, {per_sec}]",
    ) {
        pb.set_style(style);
    }
    pb.set_message(name.to_string());
    pb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_episodes() {
        let mut all: Vec<usize> = (1..=3)
            .flat_map(|i| Shard { index: i, count: 3 }.episodes(10))
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        for (i, n, e) in [(1, 3, 10), (3, 3, 10), (2, 4, 1), (1, 1, 0), (5, 7, 100)] {
            let s = Shard { index: i, count: n };
            assert_eq!(s.len(e), s.episodes(e).count(), "{i}/{n} of {e}");
            assert!(s.episodes(e).enumerate().all(|(j, k)| s.nth(j) == k));
        }
        // a huge campaign is never materialised
        let huge = Shard { index: 2, count: 3 };
        assert_eq!(huge.len(usize::MAX), usize::MAX / 3);
        assert_eq!(Shard::parse("2/3").ok(), Some(Shard { index: 2, count: 3 }));
        for bad in ["0/3", "4/3", "1", "a/b", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
