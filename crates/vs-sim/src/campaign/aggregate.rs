//! The aggregate table, computed from the rows alone (so that `merge` gives the
//! same table as one run): per strategy, the success rate with its Wilson 95 %
//! interval, the median and 90th percentile of the final errors, the prediction
//! RMSE while fewer than 3 points are measured, the frames to converge; the
//! success rate per occlusion-duration bin; and the paired comparisons.
//!
//! Every statistic is over the feasible episodes: those whose window holds
//! every desired feature `s*` ([`EpisodeRow::window_holds_goal`]). A window
//! that leaves some `s*` outside makes success by measurement impossible;
//! those episodes are counted apart ([`Aggregate::infeasible_episodes`],
//! [`StrategyStats::infeasible`]), not mixed into the rates.

use crate::campaign::rows::EpisodeRow;
use crate::campaign::spec::{CompareSpec, Subset};
use crate::campaign::stats::{Z_95, binomial_two_sided_p, quantile, sorted, wilson_interval};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Significance level of the comparisons' verdicts.
pub const ALPHA: f64 = 0.05;

/// A success count with its rate and Wilson 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rate {
    /// Runs counted.
    pub n: usize,
    /// Successes among them.
    pub successes: usize,
    /// `successes / n` (NaN-free: 0 when `n = 0`).
    pub rate: f64,
    /// Wilson 95 % interval of the rate.
    pub ci95: [f64; 2],
}

impl Rate {
    /// The rate of `successes` out of `n`.
    pub fn new(successes: usize, n: usize) -> Self {
        Self {
            n,
            successes,
            rate: if n > 0 {
                successes as f64 / n as f64
            } else {
                0.0
            },
            ci95: wilson_interval(successes, n, Z_95),
        }
    }

    fn of<'a>(rows: impl Iterator<Item = &'a EpisodeRow>) -> Self {
        let (mut n, mut k) = (0, 0);
        for r in rows {
            n += 1;
            k += usize::from(r.success);
        }
        Self::new(k, n)
    }
}

/// The median and the 90th percentile of a sample (`None` when empty).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Values counted.
    pub n: usize,
    /// Median.
    pub median: Option<f64>,
    /// 90th percentile.
    pub p90: Option<f64>,
}

impl Spread {
    /// Median and 90th percentile by `quantile` (NaN values count as the
    /// largest).
    pub fn of(values: Vec<f64>) -> Self {
        let v = sorted(values);
        Self {
            n: v.len(),
            median: quantile(&v, 0.5),
            p90: quantile(&v, 0.9),
        }
    }
}

/// One strategy's line of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrategyStats {
    /// Strategy name.
    pub strategy: String,
    /// Success over every episode.
    pub success: Rate,
    /// Runs that converged by the stop rule.
    pub converged: usize,
    /// Final `||s_true - s*||`, normalized.
    pub final_true_error: Spread,
    /// Final camera pose error, m.
    pub final_pose_error_m: Spread,
    /// Final camera pose error, rad.
    pub final_pose_error_rad: Spread,
    /// Per-run prediction RMSE over the frames with fewer than 3 measured
    /// points, px (runs that had such frames).
    pub outage_rmse_px: Spread,
    /// Frames to converge (converged runs).
    pub frames_to_converge: Spread,
    /// Success over the runs with at least one frame with fewer than 3
    /// measured points.
    pub success_below_3: Rate,
    /// Success over the runs that always had 3 or more measured points.
    pub success_at_least_3: Rate,
    /// Success split by the points inside the window at t0: 4 or more, 3,
    /// fewer than 3 ([`EpisodeRow::visible_t0`]).
    #[serde(default)]
    pub success_by_visible_t0: [Rate; 3],
    /// The runs on infeasible episodes (a window that leaves some `s*`
    /// outside), left out of every other field: their count and the
    /// success rule's verdict on them (by the final pose alone).
    #[serde(default)]
    pub infeasible: Rate,
}

/// The class of [`EpisodeRow::visible_t0`] in
/// [`StrategyStats::success_by_visible_t0`]: 0 for 4 or more points, 1 for 3,
/// 2 for fewer.
pub fn visible_t0_class(r: &EpisodeRow) -> usize {
    match r.visible_t0 {
        4.. => 0,
        3 => 1,
        _ => 2,
    }
}

impl Default for Rate {
    fn default() -> Self {
        Self::new(0, 0)
    }
}

/// The success rates of one occlusion-duration bin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DurationBin {
    /// Lower edge, s (`None` for the episodes without an occluder).
    pub lo: Option<f64>,
    /// Upper edge, s (included for the last bin).
    pub hi: Option<f64>,
    /// Episodes in the bin.
    pub episodes: usize,
    /// Per strategy, in table order.
    pub rates: Vec<Rate>,
}

impl DurationBin {
    /// The bin's centre, s (`None` without an occluder).
    pub fn centre(&self) -> Option<f64> {
        Some(0.5 * (self.lo? + self.hi?))
    }
}

/// A paired comparison's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The strategy claimed better.
    pub better: String,
    /// The strategy it is compared with.
    pub than: String,
    /// `all` or `below_3`.
    pub subset: String,
    /// Episodes compared.
    pub pairs: usize,
    /// Both succeeded.
    pub both: usize,
    /// Only `better` succeeded.
    pub only_better: usize,
    /// Only `than` succeeded.
    pub only_than: usize,
    /// Success rate of `better` on the pairs.
    pub rate_better: Rate,
    /// Success rate of `than` on the pairs.
    pub rate_than: Rate,
    /// Exact two-sided McNemar p-value on the discordant pairs.
    pub p_value: f64,
    /// Pairs where `better` ended with the smaller final pose error (m).
    pub lower_pose_error: usize,
    /// Pairs where `than` ended with the smaller one.
    pub higher_pose_error: usize,
    /// Exact two-sided sign-test p-value on the final pose errors.
    pub p_value_pose_error: f64,
    /// `only_better > only_than` and `p_value < 0.05`.
    pub holds: bool,
}

/// The whole aggregate (`aggregate.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    /// Campaign name.
    pub campaign: String,
    /// Episodes in the rows (feasible and infeasible).
    pub episodes: usize,
    /// Of those, the episodes whose window leaves some `s*` outside, left out
    /// of the strategies' rates, the bins and the comparisons.
    #[serde(default)]
    pub infeasible_episodes: usize,
    /// Per strategy, in table order.
    pub strategies: Vec<StrategyStats>,
    /// Success by occlusion duration (the first bin: no occluder, when any
    /// episode has none).
    pub by_duration: Vec<DurationBin>,
    /// The comparisons asked for.
    pub comparisons: Vec<Comparison>,
}

/// Strategies in order of first appearance in the rows.
pub fn strategy_order(rows: &[EpisodeRow]) -> Vec<String> {
    let mut order: Vec<String> = Vec::new();
    for r in rows {
        if !order.contains(&r.strategy) {
            order.push(r.strategy.clone());
        }
    }
    order
}

fn below_3(r: &EpisodeRow) -> bool {
    r.frames_below_3 > 0
}

/// `rows`: the strategy's feasible runs; `infeasible`: its other runs.
fn strategy_stats(name: &str, rows: &[&EpisodeRow], infeasible: &[&EpisodeRow]) -> StrategyStats {
    let pick = |f: fn(&EpisodeRow) -> f64| Spread::of(rows.iter().map(|r| f(r)).collect());
    StrategyStats {
        strategy: name.to_string(),
        success: Rate::of(rows.iter().copied()),
        converged: rows.iter().filter(|r| r.converged).count(),
        final_true_error: Spread::of(rows.iter().filter_map(|r| r.final_true_error).collect()),
        final_pose_error_m: pick(|r| r.final_pose_error_m),
        final_pose_error_rad: pick(|r| r.final_pose_error_rad),
        outage_rmse_px: Spread::of(rows.iter().filter_map(|r| r.outage_rmse_px).collect()),
        frames_to_converge: Spread::of(
            rows.iter()
                .filter_map(|r| r.frames_to_converge.map(|f| f as f64))
                .collect(),
        ),
        success_below_3: Rate::of(rows.iter().copied().filter(|r| below_3(r))),
        success_at_least_3: Rate::of(rows.iter().copied().filter(|r| !below_3(r))),
        success_by_visible_t0: core::array::from_fn(|c| {
            Rate::of(rows.iter().copied().filter(|r| visible_t0_class(r) == c))
        }),
        infeasible: Rate::of(infeasible.iter().copied()),
    }
}

/// The duration bins: `bins` equal bins over `[lo, hi]` (the campaign's
/// duration range; one bin when `lo == hi`), after a bin of the episodes
/// without an occluder when there are any.
fn duration_bins(
    order: &[String],
    by_strategy: &[Vec<&EpisodeRow>],
    range: [f64; 2],
    bins: usize,
) -> Vec<DurationBin> {
    let bins = bins.max(1);
    let width = (range[1] - range[0]) / bins as f64;
    let bin_of = |d: f64| -> usize {
        if width > 0.0 {
            (((d - range[0]) / width).floor().max(0.0) as usize).min(bins - 1)
        } else {
            0
        }
    };
    let first = by_strategy.first().map_or(&[][..], |v| &v[..]);
    let mut out = Vec::new();
    let none = |r: &EpisodeRow| r.occlusion_side == "none";
    if first.iter().any(|r| none(r)) {
        out.push(DurationBin {
            lo: None,
            hi: None,
            episodes: first.iter().filter(|r| none(r)).count(),
            rates: by_strategy
                .iter()
                .map(|v| Rate::of(v.iter().copied().filter(|r| none(r))))
                .collect(),
        });
    }
    for b in 0..bins {
        let in_bin = |r: &EpisodeRow| !none(r) && bin_of(r.occlusion_duration) == b;
        out.push(DurationBin {
            lo: Some(range[0] + width * b as f64),
            hi: Some(if b + 1 == bins {
                range[1]
            } else {
                range[0] + width * (b + 1) as f64
            }),
            episodes: first.iter().filter(|r| in_bin(r)).count(),
            rates: by_strategy
                .iter()
                .map(|v| Rate::of(v.iter().copied().filter(|r| in_bin(r))))
                .collect(),
        });
    }
    debug_assert_eq!(out.first().map_or(0, |b| b.rates.len()), order.len());
    out
}

fn compare(c: &CompareSpec, rows: &[&EpisodeRow]) -> Comparison {
    let mut a: BTreeMap<usize, &EpisodeRow> = BTreeMap::new();
    let mut b: BTreeMap<usize, &EpisodeRow> = BTreeMap::new();
    for &r in rows {
        if r.strategy == c.better {
            a.insert(r.episode, r);
        } else if r.strategy == c.than {
            b.insert(r.episode, r);
        }
    }
    let pairs: Vec<(&EpisodeRow, &EpisodeRow)> = a
        .iter()
        .filter_map(|(e, ra)| b.get(e).map(|rb| (*ra, *rb)))
        .filter(|(ra, rb)| match c.subset {
            Subset::All => true,
            Subset::Below3 => below_3(ra) || below_3(rb),
        })
        .collect();
    let count = |f: &dyn Fn(&EpisodeRow, &EpisodeRow) -> bool| {
        pairs.iter().filter(|(x, y)| f(x, y)).count()
    };
    let both = count(&|x, y| x.success && y.success);
    let only_better = count(&|x, y| x.success && !y.success);
    let only_than = count(&|x, y| !x.success && y.success);
    // NaN errors (a run that failed before any pose) count as the larger
    let lower = |x: f64, y: f64| x < y || (!x.is_nan() && y.is_nan());
    let lower_pose_error = count(&|x, y| lower(x.final_pose_error_m, y.final_pose_error_m));
    let higher_pose_error = count(&|x, y| lower(y.final_pose_error_m, x.final_pose_error_m));
    let p_value = binomial_two_sided_p(only_better, only_better + only_than);
    Comparison {
        better: c.better.clone(),
        than: c.than.clone(),
        subset: c.subset.name().to_string(),
        pairs: pairs.len(),
        both,
        only_better,
        only_than,
        rate_better: Rate::of(pairs.iter().map(|(x, _)| *x)),
        rate_than: Rate::of(pairs.iter().map(|(_, y)| *y)),
        p_value,
        lower_pose_error,
        higher_pose_error,
        p_value_pose_error: binomial_two_sided_p(
            lower_pose_error,
            lower_pose_error + higher_pose_error,
        ),
        holds: only_better > only_than && p_value < ALPHA,
    }
}

/// `set` split by strategy, in `order`.
fn of_strategy<'a>(order: &[String], set: &[&'a EpisodeRow]) -> Vec<Vec<&'a EpisodeRow>> {
    order
        .iter()
        .map(|s| set.iter().copied().filter(|r| &r.strategy == s).collect())
        .collect()
}

/// The aggregate of `rows` (any order). `duration_range` and `bins` define
/// the occlusion-duration bins; `comparisons` are run on the rows' episodes.
/// The rows of infeasible episodes (`window_holds_goal` false) are counted
/// apart and enter no rate, bin or comparison.
pub fn aggregate(
    campaign: &str,
    rows: &[EpisodeRow],
    duration_range: [f64; 2],
    bins: usize,
    comparisons: &[CompareSpec],
) -> Aggregate {
    let order = strategy_order(rows);
    let (feasible, infeasible): (Vec<&EpisodeRow>, Vec<&EpisodeRow>) =
        rows.iter().partition(|r| r.window_holds_goal);
    let by_strategy = of_strategy(&order, &feasible);
    let infeasible_by_strategy = of_strategy(&order, &infeasible);
    let distinct = |set: &[&EpisodeRow]| {
        let mut episodes: Vec<usize> = set.iter().map(|r| r.episode).collect();
        episodes.sort_unstable();
        episodes.dedup();
        episodes.len()
    };
    Aggregate {
        campaign: campaign.to_string(),
        episodes: distinct(&rows.iter().collect::<Vec<_>>()),
        infeasible_episodes: distinct(&infeasible),
        strategies: order
            .iter()
            .zip(by_strategy.iter().zip(&infeasible_by_strategy))
            .map(|(s, (v, w))| strategy_stats(s, v, w))
            .collect(),
        by_duration: duration_bins(&order, &by_strategy, duration_range, bins),
        comparisons: comparisons.iter().map(|c| compare(c, &feasible)).collect(),
    }
}

fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{:.*}", digits, x * scale))
}

fn sci(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.2e}"))
}

/// A p-value; one below the smallest normal f64 is shown as a bound.
fn pval(p: f64) -> String {
    if p < f64::MIN_POSITIVE {
        "< 1e-300".to_string()
    } else {
        format!("{p:.2e}")
    }
}

fn pct(r: &Rate) -> String {
    if r.n == 0 {
        return "-".to_string();
    }
    format!(
        "{:.1} % [{:.2}, {:.2}]",
        100.0 * r.rate,
        100.0 * r.ci95[0],
        100.0 * r.ci95[1]
    )
}

impl Aggregate {
    /// The tables as markdown: strategies, success by occlusion duration,
    /// comparisons.
    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "## Campaign `{}`: {} episodes\n\n{} of them infeasible (a window that leaves some desired feature `s*` outside: no run can converge on measured features), left out of every table but the last; the tables are over the {} feasible episodes.\n\nSuccess rates with their Wilson 95 % interval. Final errors against the truth: image error `||s - s*||` (normalized) and camera pose error (mm). Prediction RMSE: per run, over the predicted features of the frames with fewer than 3 measured points (px); median over the runs that had such frames.\n\n",
            self.campaign,
            self.episodes,
            self.infeasible_episodes,
            self.episodes - self.infeasible_episodes.min(self.episodes),
        );
        s.push_str("| strategy | runs | success [95 % CI] | converged | image error median | p90 | pose error median (mm) | p90 (mm) | prediction RMSE < 3 pts (px) | frames to converge median | p90 | runs with < 3 pts | success with < 3 pts | success with >= 3 pts |\n");
        s.push_str("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n");
        for st in &self.strategies {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                st.strategy,
                st.success.n,
                pct(&st.success),
                st.converged,
                sci(st.final_true_error.median),
                sci(st.final_true_error.p90),
                opt(st.final_pose_error_m.median, 1e3, 3),
                opt(st.final_pose_error_m.p90, 1e3, 3),
                opt(st.outage_rmse_px.median, 1.0, 2),
                opt(st.frames_to_converge.median, 1.0, 0),
                opt(st.frames_to_converge.p90, 1.0, 0),
                st.success_below_3.n,
                pct(&st.success_below_3),
                pct(&st.success_at_least_3),
            ));
        }
        s.push_str("\n### Success rate by the points inside the window at t0\n\nWith fewer than 3 points at the start the pose is not observable until more come into view.\n\n| strategy | 4 or more | 3 | fewer than 3 |\n|---|---|---|---|\n");
        for st in &self.strategies {
            let [a, b, c] = &st.success_by_visible_t0;
            s.push_str(&format!(
                "| {} | {} of {}: {} | {} of {}: {} | {} of {}: {} |\n",
                st.strategy,
                a.successes,
                a.n,
                pct(a),
                b.successes,
                b.n,
                pct(b),
                c.successes,
                c.n,
                pct(c),
            ));
        }
        s.push_str("\n### Success rate by occlusion duration\n\n| occlusion (s) | episodes |");
        for st in &self.strategies {
            s.push_str(&format!(" {} |", st.strategy));
        }
        s.push_str("\n|---|---:|");
        for _ in &self.strategies {
            s.push_str("---:|");
        }
        s.push('\n');
        for b in &self.by_duration {
            let label = match (b.lo, b.hi) {
                (Some(lo), Some(hi)) => format!("{lo:.2} - {hi:.2}"),
                _ => "no occluder".to_string(),
            };
            s.push_str(&format!("| {label} | {} |", b.episodes));
            for r in &b.rates {
                if r.n == 0 {
                    s.push_str(" - |");
                } else {
                    s.push_str(&format!(" {:.1} % |", 100.0 * r.rate));
                }
            }
            s.push('\n');
        }
        s.push_str(&self.infeasible_markdown());
        if !self.comparisons.is_empty() {
            s.push_str("\n### Paired comparisons (same episodes)\n\nExact McNemar test on the episodes only one of the two strategies succeeded in; sign test on the final pose errors. A claim holds when the first strategy wins more discordant pairs and p < 0.05.\n\n");
            s.push_str("| claim | episodes | pairs | success (first) | success (second) | only first | only second | p (McNemar) | lower pose error (first / second) | p (sign) | holds |\n");
            s.push_str("|---|---|---:|---|---|---:|---:|---:|---|---:|---|\n");
            for c in &self.comparisons {
                s.push_str(&format!(
                    "| {} beats {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {} |\n",
                    c.better,
                    c.than,
                    if c.subset == "below_3" {
                        "< 3 points in a frame"
                    } else {
                        "all"
                    },
                    c.pairs,
                    pct(&c.rate_better),
                    pct(&c.rate_than),
                    c.only_better,
                    c.only_than,
                    pval(c.p_value),
                    c.lower_pose_error,
                    c.higher_pose_error,
                    pval(c.p_value_pose_error),
                    if c.holds { "yes" } else { "no" },
                ));
            }
        }
        s
    }

    /// The section of the infeasible episodes: per strategy, the runs and
    /// the success rule's verdict on them (by the final pose alone).
    fn infeasible_markdown(&self) -> String {
        let mut s = format!(
            "\n### Infeasible windows (some `s*` outside the window)\n\n{} episodes, not in the tables above. A run there cannot converge on measured features; the success rule judges its final pose alone.\n\n",
            self.infeasible_episodes
        );
        if self.infeasible_episodes == 0 {
            return s;
        }
        s.push_str("| strategy | runs | success [95 % CI] |\n|---|---:|---|\n");
        for st in &self.strategies {
            s.push_str(&format!(
                "| {} | {} | {} |\n",
                st.strategy,
                st.infeasible.n,
                pct(&st.infeasible)
            ));
        }
        s
    }
}
