//! A campaign's output directory and the merging of shards:
//! `episodes.csv`, `campaign.json` (what was run), `aggregate.json`,
//! `aggregate.md` and the plots.

use crate::campaign::aggregate::{Aggregate, aggregate};
use crate::campaign::rows::{EpisodeRow, MAX_ROW_BYTES, for_each_row, write_rows};
use crate::campaign::runner::{Campaign, Shard};
use crate::campaign::spec::{CompareSpec, SuccessSpec};
use crate::campaign::strategy::Strategy;
use crate::error::SimError;
use crate::report::atomic::{
    MARKER, Staging, check_files_replaceable, write_file_atomic, write_file_atomic_with, write_json,
};
use crate::scenario::limits::{MAX_DURATION_BINS, MAX_EPISODES, MAX_ITEMS};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// What a directory's rows are (`campaign.json`): enough to check that shards
/// belong together and to recompute the aggregate from the rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignMeta {
    /// Campaign name.
    pub name: String,
    /// Campaign seed.
    pub seed: u64,
    /// Episodes of the whole campaign.
    pub episodes: usize,
    /// Strategies, in table order.
    pub strategies: Vec<String>,
    /// Occlusion-duration range of the campaign, s.
    pub duration_range: [f64; 2],
    /// Occlusion-duration bins.
    pub duration_bins: usize,
    /// The success rule the rows were judged with.
    pub success: SuccessSpec,
    /// The comparisons.
    pub comparisons: Vec<CompareSpec>,
    /// This directory's slice, `[i, n]` (`[1, 1]`: the whole campaign).
    pub shard: [usize; 2],
    /// The hash of the whole resolved definition (`definition_hash`): the
    /// campaign file's every key and the base scenario's content. Shards merge
    /// only when it agrees.
    pub definition: String,
}

/// A hash of the resolved campaign definition, `fnv1a64:<16 hex digits>`: FNV-1a
/// (64 bits) over the JSON of the campaign file's keys (`base` left out) and of
/// the base scenario as read. Any difference in `max_frames`, `eps`, the model
/// error ranges, the base scenario or any other key changes it (collisions aside).
/// The base's path and the shard do not enter it.
pub fn definition_hash(campaign: &Campaign) -> String {
    use std::hash::Hasher as _;
    let mut spec = campaign.spec.clone();
    spec.base = PathBuf::new();
    let mut h = fnv::FnvHasher::default();
    for part in [
        serde_json::to_vec(&spec),
        serde_json::to_vec(&campaign.base),
    ] {
        // serialising plain data to JSON cannot fail; an error would hash as empty
        let bytes = part.unwrap_or_default();
        h.write(&(bytes.len() as u64).to_le_bytes());
        h.write(&bytes);
    }
    format!("fnv1a64:{:016x}", h.finish())
}

impl CampaignMeta {
    /// The description of `campaign` run as `shard`.
    pub fn of(campaign: &Campaign, shard: Shard) -> Self {
        let s = &campaign.spec;
        Self {
            name: campaign.name.clone(),
            seed: s.seed,
            episodes: s.episodes,
            strategies: s.strategies.clone(),
            duration_range: s.occlusion.duration,
            duration_bins: s.duration_bins,
            success: s.success,
            comparisons: s.comparisons.clone(),
            shard: [shard.index, shard.count],
            definition: definition_hash(campaign),
        }
    }

    /// The aggregate of `rows` with this campaign's bins and comparisons.
    pub fn aggregate(&self, rows: &[EpisodeRow]) -> Aggregate {
        aggregate(
            &self.name,
            rows,
            self.duration_range,
            self.duration_bins,
            &self.comparisons,
        )
    }
}

/// The files a campaign writes into its output directory, beside the marker.
pub(crate) fn output_files() -> impl Iterator<Item = String> {
    [
        "episodes.csv",
        "campaign.json",
        "aggregate.json",
        "aggregate.md",
    ]
    .into_iter()
    .map(str::to_string)
    .chain(
        crate::campaign::plots::PLOT_STEMS
            .iter()
            .flat_map(|stem| [format!("{stem}.svg"), format!("{stem}.png")]),
    )
}

/// Refuses an output directory vs-sim did not write that holds a file of
/// the names a campaign writes ([`check_files_replaceable`]).
///
/// # Errors
///
/// [`SimError::Output`] naming the file.
pub(crate) fn check_output_dir(dir: &Path) -> Result<(), SimError> {
    let names: Vec<String> = output_files().collect();
    check_files_replaceable(dir, names.iter().map(String::as_str))
}

/// Writes the rows, the meta, the aggregate (JSON and markdown) and, with
/// `plots`, the plots into `dir` (created if missing); returns the aggregate.
///
/// Every file is first written into a fresh temporary directory inside `dir`,
/// then each is renamed over its older version: a failure while writing (a
/// full disk) leaves the older outputs as they were, and the files of one
/// directory always come from one run.
///
/// # Errors
///
/// [`SimError::Io`] or [`SimError::Output`] naming the file.
pub fn write_outputs(
    dir: &Path,
    meta: &CampaignMeta,
    rows: &[EpisodeRow],
    plots: bool,
) -> Result<Aggregate, SimError> {
    check_output_dir(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| SimError::write_io(dir, e))?;
    let staging = Staging::new(dir, "campaign")?;
    let tmp = staging.path();
    let csv_path = tmp.join("episodes.csv");
    write_file_atomic_with(&csv_path, |w| {
        write_rows(w, rows).map_err(std::io::Error::other)
    })?;
    write_json(&tmp.join("campaign.json"), meta)?;
    let agg = meta.aggregate(rows);
    write_json(&tmp.join("aggregate.json"), &agg)?;
    write_file_atomic(&tmp.join("aggregate.md"), agg.to_markdown().as_bytes())?;
    if plots {
        crate::campaign::plots::write_plots(&agg, rows, Some(meta.success.pose_m), tmp)?;
    }
    // every file is complete: move them over the older ones (renames within
    // one directory do not need space)
    let entries = std::fs::read_dir(tmp).map_err(|e| SimError::io(tmp, e))?;
    for entry in entries {
        let entry = entry.map_err(|e| SimError::io(tmp, e))?;
        let name = entry.file_name();
        if name == MARKER {
            continue;
        }
        let to = dir.join(&name);
        std::fs::rename(entry.path(), &to).map_err(|e| SimError::write_io(&to, e))?;
    }
    write_file_atomic(&dir.join(MARKER), b"written by vs-sim\n")?;
    // `staging` is dropped here: its directory, now holding only the marker,
    // is removed
    drop(staging);
    Ok(agg)
}

/// The `episodes.csv` and `campaign.json` of an input of `merge`: a directory
/// holding both, or an `episodes.csv` with its `campaign.json` beside it.
fn input_files(input: &Path) -> (PathBuf, PathBuf) {
    if input.is_dir() {
        (input.join("episodes.csv"), input.join("campaign.json"))
    } else {
        let dir = input.parent().unwrap_or_else(|| Path::new("."));
        (input.to_path_buf(), dir.join("campaign.json"))
    }
}

fn read_meta(path: &Path) -> Result<CampaignMeta, SimError> {
    let text = crate::scenario::limits::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| SimError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Reads shards (directories or their `episodes.csv`) and combines their rows:
/// the metas must agree (name, seed, episodes, strategies, bins, comparisons),
/// no (episode, strategy) may appear twice, and together they must hold every
/// episode with every strategy. Rows come back sorted by episode then strategy
/// order, as one run of the whole campaign writes them.
///
/// # Errors
///
/// [`SimError::Invalid`] naming the file and the disagreeing key, an
/// impossible `shard` claim, the duplicated row, or the missing episodes;
/// [`SimError::Parse`] naming an `episodes.csv` larger than its slice's rows
/// can fill, without vs-sim's header, or with fewer rows than its slice;
/// the row errors of `rows::for_each_row` (a number not finite, an unknown
/// text); read errors naming the file.
pub fn merge(inputs: &[PathBuf]) -> Result<(CampaignMeta, Vec<EpisodeRow>), SimError> {
    let mut meta: Option<CampaignMeta> = None;
    let mut rows: Vec<EpisodeRow> = Vec::new();
    let mut seen: BTreeSet<(usize, String)> = BTreeSet::new();
    for input in inputs {
        // an input that is neither a directory nor a file is named as given
        // (`merge NAME` said only `campaign.json: cannot read`)
        if std::fs::symlink_metadata(input).is_err() {
            return Err(SimError::Io {
                path: input.clone(),
                op: "read",
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "no such shard: give a campaign's output directory or its episodes.csv",
                ),
            });
        }
        let (csv_path, meta_path) = input_files(input);
        let m = read_meta(&meta_path)?;
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: meta_path.clone(),
            key: key.to_string(),
            reason,
        };
        check_meta(&m, &bad)?;
        if let Some(first) = &meta {
            check_agree(&m, first, &bad)?;
        }
        read_shard_rows(&csv_path, &m, &mut seen, &mut rows)?;
        meta.get_or_insert(m);
    }
    let Some(mut meta) = meta else {
        return Err(SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: "merge".to_string(),
            reason: "no input".to_string(),
        });
    };
    let expected = meta.episodes * meta.strategies.len();
    if rows.len() != expected {
        let missing: Vec<usize> = (0..meta.episodes)
            .filter(|e| {
                meta.strategies
                    .iter()
                    .any(|s| !seen.contains(&(*e, s.clone())))
            })
            .collect();
        return Err(SimError::Invalid {
            path: PathBuf::from("<command line>"),
            key: "merge".to_string(),
            reason: format!(
                "{} of {} episodes are missing (first: {:?}); is a shard missing?",
                missing.len(),
                meta.episodes,
                &missing[..missing.len().min(5)]
            ),
        });
    }
    let order = |s: &str| {
        meta.strategies
            .iter()
            .position(|x| x == s)
            .unwrap_or(usize::MAX)
    };
    rows.sort_by_key(|r| (r.episode, order(&r.strategy)));
    meta.shard = [1, 1];
    Ok((meta, rows))
}

/// How a check names a key of a shard's `campaign.json` and says why.
type Bad<'a> = dyn Fn(&str, String) -> SimError + 'a;

/// A shard's meta within the bounds of a campaign file: what it claims sizes
/// what merge allocates.
fn check_meta(m: &CampaignMeta, bad: &Bad<'_>) -> Result<(), SimError> {
    if !(1..=MAX_EPISODES).contains(&m.episodes) {
        return Err(bad(
            "episodes",
            format!("{} (must be >= 1 and <= {MAX_EPISODES})", m.episodes),
        ));
    }
    if !(1..=MAX_DURATION_BINS).contains(&m.duration_bins) {
        return Err(bad(
            "duration_bins",
            format!(
                "{} (must be >= 1 and <= {MAX_DURATION_BINS})",
                m.duration_bins
            ),
        ));
    }
    if m.strategies.is_empty() || m.strategies.len() > MAX_ITEMS {
        return Err(bad(
            "strategies",
            format!("{} strategies (1 to {MAX_ITEMS})", m.strategies.len()),
        ));
    }
    if let Some(s) = m
        .strategies
        .iter()
        .find(|s| Strategy::from_name(s).is_none())
    {
        return Err(bad("strategies", format!("unknown strategy `{s}`")));
    }
    let [i, n] = m.shard;
    if !(1 <= i && i <= n && n <= m.episodes) {
        return Err(bad(
            "shard",
            format!(
                "[{i}, {n}] (must be [i, n] with 1 <= i <= n <= episodes = {})",
                m.episodes
            ),
        ));
    }
    Ok(())
}

/// The rows of the slice a shard's meta claims: its episodes times its
/// strategies (the meta checked by [`check_meta`]).
fn shard_rows(m: &CampaignMeta) -> usize {
    let shard = Shard {
        index: m.shard[0],
        count: m.shard[1],
    };
    shard.len(m.episodes) * m.strategies.len()
}

/// Refuses, from its metadata and before any byte is read, a shard's
/// `episodes.csv` larger than the rows its `campaign.json` claims can fill:
/// a sparse file of 20 GB was read as one record growing without bound.
fn check_shard_size(csv_path: &Path, m: &CampaignMeta) -> Result<(), SimError> {
    crate::scenario::limits::check_regular_file(csv_path)?;
    let size = std::fs::metadata(csv_path)
        .map_err(|e| SimError::io(csv_path, e))?
        .len();
    let rows = shard_rows(m) as u64;
    let most = (rows + 1).saturating_mul(MAX_ROW_BYTES);
    if size > most {
        return Err(SimError::Parse {
            path: csv_path.to_path_buf(),
            message: format!(
                "{size} bytes, more than the {rows} rows (and header) of slice {}/{} \
                 of its campaign.json can fill at {MAX_ROW_BYTES} bytes a row",
                m.shard[0], m.shard[1]
            ),
        });
    }
    Ok(())
}

/// A shard's meta agrees with the first shard's.
fn check_agree(m: &CampaignMeta, first: &CampaignMeta, bad: &Bad<'_>) -> Result<(), SimError> {
    if m.name != first.name {
        return Err(bad(
            "name",
            format!("`{}`, other shards are `{}`", m.name, first.name),
        ));
    }
    if m.seed != first.seed {
        return Err(bad(
            "seed",
            format!("{}, other shards have {}", m.seed, first.seed),
        ));
    }
    if m.episodes != first.episodes {
        return Err(bad(
            "episodes",
            format!("{}, other shards have {}", m.episodes, first.episodes),
        ));
    }
    if m.strategies != first.strategies {
        return Err(bad(
            "strategies",
            format!(
                "{:?}, other shards have {:?}",
                m.strategies, first.strategies
            ),
        ));
    }
    if m.duration_range != first.duration_range
        || m.duration_bins != first.duration_bins
        || m.comparisons != first.comparisons
        || m.success != first.success
    {
        return Err(bad(
            "duration_range",
            "bins, success rule or comparisons differ from the other shards'".to_string(),
        ));
    }
    if m.definition != first.definition {
        return Err(bad(
            "definition",
            format!(
                "{}, other shards have {}: the campaigns differ (a key of the \
                 campaign file such as max_frames, eps or the model ranges, or \
                 the base scenario)",
                m.definition, first.definition
            ),
        ));
    }
    Ok(())
}

/// Reads a shard's rows into `rows`: each of a campaign strategy and
/// episode, and none seen before (`seen`). The file is no larger than its
/// meta's slice can fill ([`check_shard_size`]) and holds at least the
/// slice's rows (an empty or truncated file is refused, named).
fn read_shard_rows(
    csv_path: &Path,
    m: &CampaignMeta,
    seen: &mut BTreeSet<(usize, String)>,
    rows: &mut Vec<EpisodeRow>,
) -> Result<(), SimError> {
    check_shard_size(csv_path, m)?;
    let mut count = 0usize;
    for_each_row(csv_path, |r| {
        if !m.strategies.contains(&r.strategy) {
            return Err(SimError::Invalid {
                path: csv_path.to_path_buf(),
                key: "strategy".to_string(),
                reason: format!(
                    "episode {}: `{}` is not a campaign strategy",
                    r.episode, r.strategy
                ),
            });
        }
        if r.episode >= m.episodes {
            return Err(SimError::Invalid {
                path: csv_path.to_path_buf(),
                key: "episode".to_string(),
                reason: format!("{} (the campaign has {} episodes)", r.episode, m.episodes),
            });
        }
        if !seen.insert((r.episode, r.strategy.clone())) {
            return Err(SimError::Invalid {
                path: csv_path.to_path_buf(),
                key: "episode".to_string(),
                reason: format!(
                    "episode {} with strategy `{}` is in more than one input",
                    r.episode, r.strategy
                ),
            });
        }
        rows.push(r);
        count += 1;
        Ok(())
    })?;
    let expected = shard_rows(m);
    if count < expected {
        return Err(SimError::Parse {
            path: csv_path.to_path_buf(),
            message: format!(
                "{count} rows, fewer than the {expected} of slice {}/{} of its \
                 campaign.json: the file is truncated",
                m.shard[0], m.shard[1]
            ),
        });
    }
    Ok(())
}
