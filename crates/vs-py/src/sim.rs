//! vs-sim for Python: a scenario file run to its log (numpy arrays) and
//! summary (a dict), and comparison campaigns. Both release the GIL while
//! they run.

use crate::errors::{Kind, raise, sim_to_py, value_error};
use crate::limits::Int;
use crate::source::{collect_overrides, looks_like_path, scenario_source};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use vs_geom::ImagePoint;
use vs_sim::bundled;
use vs_sim::campaign::{
    Aggregate, Campaign, CampaignMeta, EpisodeRow, RunOptions, Shard, merge, write_outputs,
};
use vs_sim::{FrameRecord, RunLog, Simulation};

/// A JSON text as Python objects (`json.loads`).
pub(crate) fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

pub(crate) fn to_json<T: serde::Serialize>(value: &T) -> PyResult<String> {
    serde_json::to_string(value).map_err(|e| value_error(format!("JSON encoding: {e}")))
}

/// The log's frames as arrays (F frames, N features).
fn log_dict<'py>(py: Python<'py>, log: &RunLog) -> PyResult<Bound<'py, PyDict>> {
    let n = log.n_features();
    let d = frames_dict(py, &log.frames, n)?;
    d.set_item("s_star", stars(py, &log.s_star, n))?;
    d.set_item("period", log.period)?;
    let cam = &log.camera;
    d.set_item(
        "camera",
        (cam.px, cam.py, cam.u0, cam.v0, cam.width, cam.height),
    )?;
    d.set_item("name", &log.name)?;
    Ok(d)
}

/// The desired features of each task, (tasks, N, 2).
pub(crate) fn stars<'py>(
    py: Python<'py>,
    s_star: &[Vec<ImagePoint>],
    n: usize,
) -> Bound<'py, PyArray3<f64>> {
    let stars = PyArray3::<f64>::zeros(py, [s_star.len(), n, 2], false);
    {
        // fresh array, no other reference: the write cannot conflict
        let mut w = stars.readwrite();
        let mut a = w.as_array_mut();
        for (t, task) in s_star.iter().enumerate() {
            for (i, p) in task.iter().enumerate().take(n) {
                a[[t, i, 0]] = p.x;
                a[[t, i, 1]] = p.y;
            }
        }
    }
    stars
}

/// Frames as arrays (F frames, N features): the per-frame keys of the log.
pub(crate) fn frames_dict<'py>(
    py: Python<'py>,
    frames: &[FrameRecord],
    n: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let f = frames.len();
    let d = PyDict::new(py);
    let col = |get: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..f).map(get).collect() };
    d.set_item(
        "k",
        PyArray1::from_vec(py, frames.iter().map(|r| r.k as i64).collect()),
    )?;
    d.set_item("t", PyArray1::from_vec(py, col(&|i| frames[i].t)))?;
    let s = PyArray3::<f64>::zeros(py, [f, n, 2], false);
    let s_true = PyArray3::<f64>::zeros(py, [f, n, 2], false);
    let z_true = PyArray2::<f64>::zeros(py, [f, n], false);
    let z_model = PyArray2::<f64>::zeros(py, [f, n], false);
    let measured = PyArray2::<bool>::zeros(py, [f, n], false);
    let c_v = PyArray2::<f64>::zeros(py, [f, 6], false);
    let c_m_o = PyArray2::<f64>::zeros(py, [f, 6], false);
    {
        let (mut w_s, mut w_st) = (s.readwrite(), s_true.readwrite());
        let (mut w_zt, mut w_zm) = (z_true.readwrite(), z_model.readwrite());
        let mut w_m = measured.readwrite();
        let (mut w_v, mut w_p) = (c_v.readwrite(), c_m_o.readwrite());
        let (mut a_s, mut a_st) = (w_s.as_array_mut(), w_st.as_array_mut());
        let (mut a_zt, mut a_zm) = (w_zt.as_array_mut(), w_zm.as_array_mut());
        let mut a_m = w_m.as_array_mut();
        let (mut a_v, mut a_p) = (w_v.as_array_mut(), w_p.as_array_mut());
        for (k, r) in frames.iter().enumerate() {
            for i in 0..n.min(r.s.len()) {
                a_s[[k, i, 0]] = r.s[i].x;
                a_s[[k, i, 1]] = r.s[i].y;
                a_st[[k, i, 0]] = r.s_true[i].x;
                a_st[[k, i, 1]] = r.s_true[i].y;
                a_zt[[k, i]] = r.z_true[i];
                a_zm[[k, i]] = r.z_model[i];
                a_m[[k, i]] = r.measured[i];
            }
            let v = r.c_v.to_vector6();
            for j in 0..6 {
                a_v[[k, j]] = v[j];
                a_p[[k, j]] = r.c_m_o[j];
            }
        }
    }
    d.set_item("s", s)?;
    d.set_item("measured", measured)?;
    d.set_item("s_true", s_true)?;
    d.set_item("z_true", z_true)?;
    d.set_item("z_model", z_model)?;
    d.set_item("c_v", c_v)?;
    d.set_item("c_m_o", c_m_o)?;
    // the arm's joints (dof = 0 for a free-flying camera); every frame of a
    // run has the same count, the first frame gives it
    let dof = frames.first().map_or(0, |r| r.q.len());
    let q = PyArray2::<f64>::zeros(py, [f, dof], false);
    let q_dot = PyArray2::<f64>::zeros(py, [f, dof], false);
    {
        let (mut w_q, mut w_qd) = (q.readwrite(), q_dot.readwrite());
        let (mut a_q, mut a_qd) = (w_q.as_array_mut(), w_qd.as_array_mut());
        for (k, r) in frames.iter().enumerate() {
            for (j, v) in r.q.iter().enumerate().take(dof) {
                a_q[[k, j]] = *v;
            }
            for (j, v) in r.q_dot.iter().enumerate().take(dof) {
                a_qd[[k, j]] = *v;
            }
        }
    }
    d.set_item("q", q)?;
    d.set_item("q_dot", q_dot)?;
    d.set_item(
        "err_norm",
        PyArray1::from_vec(py, col(&|i| frames[i].err_norm)),
    )?;
    d.set_item(
        "task",
        PyArray1::from_vec(py, frames.iter().map(|r| r.task as i64).collect()),
    )?;
    d.set_item(
        "pose_corrected",
        PyArray1::from_vec(py, frames.iter().map(|r| r.pose_corrected).collect()),
    )?;
    Ok(d)
}

/// Runs a scenario to its stop rule.
///
/// Args:
///     source: a scenario file (TOML, docs/scenarios.md) or the name of a
///         bundled scenario (`bundled_scenarios()`).
///     overrides: dotted keys and values, as for `Simulation`.
///
/// Returns:
///     (log, summary): the per-frame log as a dict of numpy arrays (`k`, `t`
///     (F,); `s`, `s_true` (F, N, 2); `measured`, `z_true`, `z_model` (F, N);
///     `c_v`, `c_m_o` (F, 6); `q`, `q_dot` (F, dof; dof = 0 without an
///     arm); `err_norm`, `task`, `pose_corrected` (F,);
///     `s_star` (tasks, N, 2); `period`, `camera`, `name`), and the summary
///     as in `summary.json`.
///
/// Raises:
///     NotFoundError: neither a file nor a bundled name. InvalidValueError:
///     the scenario is invalid or the run failed.
#[pyfunction]
#[pyo3(signature = (source, overrides=None))]
pub fn run_scenario<'py>(
    py: Python<'py>,
    source: PathBuf,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>)> {
    let overrides = collect_overrides(overrides, None)?;
    // the file is read, parsed and run with the GIL released
    let out = py.detach(|| -> PyResult<_> {
        let src = scenario_source(&source)?;
        let (scn, _) = src.scenario(&overrides)?;
        Simulation::new(&scn, &src.path)
            .and_then(|sim| sim.run(true))
            .map_err(sim_to_py)
    })?;
    let log = log_dict(py, &out.log)?;
    let summary = json_to_py(py, &to_json(&out.summary)?)?;
    Ok((log, summary))
}

/// Validates a scenario (a file or a bundled name) without running it.
///
/// Raises:
///     NotFoundError, InvalidValueError.
#[pyfunction]
#[pyo3(signature = (source, overrides=None))]
pub fn check_scenario(source: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    let src = scenario_source(&source)?;
    let (scn, _) = src.scenario(&collect_overrides(overrides, None)?)?;
    let sim = Simulation::new(&scn, &src.path).map_err(sim_to_py)?;
    sim.check_start(&src.path).map_err(sim_to_py)
}

/// The names of the bundled scenarios, in the order of the paper suite.
#[pyfunction]
pub fn bundled_scenarios() -> Vec<&'static str> {
    bundled::SCENARIOS.iter().map(|f| f.name).collect()
}

/// The names of the bundled campaigns.
#[pyfunction]
pub fn bundled_campaigns() -> Vec<&'static str> {
    bundled::CAMPAIGNS.iter().map(|f| f.name).collect()
}

/// `(i, n)`: slice `i` of `n` (1-based), as `--shard i/n`.
fn shard_of(shard: Option<(Int, Int)>) -> PyResult<Shard> {
    let Some((i, n)) = shard else {
        return Ok(Shard::ALL);
    };
    let count: usize = n.get("shard count", 1, u64::from(u32::MAX))?;
    let index: usize = i.get("shard index", 1, count as u64)?;
    Ok(Shard { index, count })
}

/// The outputs of a campaign as Python objects: `rows`, `aggregate`, `table`.
fn campaign_dict<'py>(
    py: Python<'py>,
    rows: &[EpisodeRow],
    agg: &Aggregate,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rows", json_to_py(py, &to_json(&rows)?)?)?;
    d.set_item("aggregate", json_to_py(py, &to_json(agg)?)?)?;
    d.set_item("table", agg.to_markdown())?;
    Ok(d)
}

/// Runs a comparison campaign (docs/campaign.md): every strategy over the
/// campaign's randomized episodes, in parallel.
///
/// Args:
///     source: a campaign file, or the name of a bundled campaign
///         (`bundled_campaigns()`).
///     episodes: replaces the campaign's `episodes` (`--episodes`).
///     seed: replaces the campaign's `seed` (`--seed`).
///     shard: `(i, n)`: run slice i of n (1-based, `--shard i/n`); the rows
///         of the slices, merged (`merge_campaign`), are the whole campaign's.
///     threads: worker threads (default: one per core; 1 to 256).
///     out: when given, the outputs (rows, aggregate, table) are written
///         there as `vs-sim campaign --out` does.
///     plots: with `out`, draw the campaign's plots too.
///
/// Returns:
///     dict: `rows` (a list of dicts, one per episode and strategy),
///     `aggregate` (the aggregate as in aggregate.json) and `table` (the
///     comparison table, markdown).
#[pyfunction]
#[pyo3(signature = (source, *, episodes=None, seed=None, shard=None, threads=None, out=None, plots=false))]
#[allow(clippy::too_many_arguments)]
pub fn run_campaign<'py>(
    py: Python<'py>,
    source: PathBuf,
    episodes: Option<Int>,
    seed: Option<Int>,
    shard: Option<(Int, Int)>,
    threads: Option<Int>,
    out: Option<PathBuf>,
    plots: bool,
) -> PyResult<Bound<'py, PyDict>> {
    // the simulator bounds the workers (256) and the episodes; here only
    // the conversion
    let threads = threads
        .map(|t| t.get::<usize>("threads", 1, u64::from(u32::MAX)))
        .transpose()?;
    let episodes = episodes
        .map(|e| e.get::<usize>("episodes", 1, u64::from(u32::MAX)))
        .transpose()?;
    let seed = seed
        .map(|s| s.get::<u64>("seed", 0, u64::MAX))
        .transpose()?;
    let shard = shard_of(shard)?;
    if !source.is_file()
        && (looks_like_path(&source) || source.to_str().and_then(bundled::campaign).is_none())
    {
        let names = bundled_campaigns().join(", ");
        return Err(raise(
            Kind::NotFound,
            format!(
                "{}: no such file, and no bundled campaign of that name (bundled: {names})",
                source.display()
            ),
        ));
    }
    let (rows, agg) = py
        .detach(|| -> Result<_, vs_sim::SimError> {
            let campaign = Campaign::resolve(&source, episodes, seed)?;
            let options = RunOptions {
                threads,
                shard,
                ..RunOptions::default()
            };
            let rows = campaign.run(&options)?;
            let meta = CampaignMeta::of(&campaign, options.shard);
            let agg = match out.as_deref() {
                Some(dir) => write_outputs(Path::new(dir), &meta, &rows, plots)?,
                None => meta.aggregate(&rows),
            };
            Ok((rows, agg))
        })
        .map_err(sim_to_py)?;
    campaign_dict(py, &rows, &agg)
}

/// Combines the outputs of campaign shards (`run_campaign(..., shard=(i,
/// n), out=dir)`), as `vs-sim merge`: the rows of every slice, checked to
/// come from the same campaign definition, and the aggregate recomputed.
///
/// Args:
///     inputs: the shards' output directories or their `episodes.csv`.
///     out: when given, the merged outputs are written there.
///     plots: with `out`, draw the campaign's plots too.
///
/// Returns:
///     dict: as `run_campaign`.
#[pyfunction]
#[pyo3(signature = (inputs, *, out=None, plots=false))]
pub fn merge_campaign<'py>(
    py: Python<'py>,
    inputs: Vec<PathBuf>,
    out: Option<PathBuf>,
    plots: bool,
) -> PyResult<Bound<'py, PyDict>> {
    for p in &inputs {
        if !p.exists() {
            return Err(raise(
                Kind::NotFound,
                format!("campaign shard {}: no such file or directory", p.display()),
            ));
        }
    }
    let (rows, agg) = py
        .detach(|| -> Result<_, vs_sim::SimError> {
            let (meta, rows) = merge(&inputs)?;
            let agg = match out.as_deref() {
                Some(dir) => write_outputs(dir, &meta, &rows, plots)?,
                None => meta.aggregate(&rows),
            };
            Ok((rows, agg))
        })
        .map_err(sim_to_py)?;
    campaign_dict(py, &rows, &agg)
}
