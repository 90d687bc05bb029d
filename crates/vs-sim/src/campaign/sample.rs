//! Episode sampling: everything an episode draws comes from one ChaCha8 stream
//! keyed by `(campaign seed, episode index)` only, so an episode is the same on
//! any thread, in any shard, and for every strategy (paired comparison).

use crate::campaign::spec::{CampaignSpec, Coverage, Range};
use crate::campaign::strategy::Strategy;
use crate::error::SimError;
use crate::scenario::{OccluderSpec, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use vs_geom::{CameraIntrinsics, ImageWindow, Pose, project_point};

/// Draws of a rejected pose before the campaign is refused.
pub const MAX_POSE_DRAWS: usize = 1000;

/// Model points closer to the camera plane than this make a draw rejected, m.
pub const MODEL_MIN_DEPTH: f64 = 0.05;

/// Which part of the image the occluder covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The whole image.
    Full,
    /// `u < width / 2`.
    Left,
    /// `u >= width / 2`.
    Right,
    /// `v < height / 2`.
    Top,
    /// `v >= height / 2`.
    Bottom,
}

impl Side {
    /// `full`, `left`, `right`, `top`, `bottom`.
    pub fn name(&self) -> &'static str {
        match self {
            Side::Full => "full",
            Side::Left => "left",
            Side::Right => "right",
            Side::Top => "top",
            Side::Bottom => "bottom",
        }
    }

    /// The rectangle of a `width x height` image it covers, pixels.
    pub fn rect(&self, width: f64, height: f64) -> Result<ImageWindow, vs_geom::GeomError> {
        let (w2, h2) = (width / 2.0, height / 2.0);
        match self {
            Side::Full => ImageWindow::new(0.0, 0.0, width, height),
            Side::Left => ImageWindow::new(0.0, 0.0, w2, height),
            Side::Right => ImageWindow::new(w2, 0.0, width, height),
            Side::Top => ImageWindow::new(0.0, 0.0, width, h2),
            Side::Bottom => ImageWindow::new(0.0, h2, width, height),
        }
    }
}

/// The occluder of an episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Occlusion {
    /// Start time, s.
    pub start: f64,
    /// Duration, s: active over `[start, start + duration)`.
    pub duration: f64,
    /// What it covers.
    pub side: Side,
}

/// One episode's draws, shared by every strategy.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// Index in the campaign, from 0.
    pub index: usize,
    /// The seed of the run's own draws (pixel and velocity noise, drop-outs).
    pub run_seed: u64,
    /// True initial pose `x(t0)`, `(t, theta u)`.
    pub c_m_o: [f64; 6],
    /// Initial model `x_m(t0)`, `(t, theta u)`.
    pub model_c_m_o: [f64; 6],
    /// Translation of the initial model error, m.
    pub model_translation_error: f64,
    /// Rotation of the initial model error, rad.
    pub model_rotation_error: f64,
    /// Half-size of the reduced field of view (normalized), if any.
    pub window_half: Option<f64>,
    /// Whether the window (or the whole image) holds every desired feature
    /// `s*` of every task where the servo puts it ([`window_holds_goal`]);
    /// false: success is impossible by measurement, the episode is infeasible.
    pub window_holds_goal: bool,
    /// The occluder, if any.
    pub occlusion: Option<Occlusion>,
    /// Pixel noise standard deviation, px.
    pub pixel_sigma: f64,
    /// Velocity noise standard deviation, m/s and rad/s.
    pub velocity_sigma: f64,
    /// Relative focal error of the estimator's intrinsics.
    pub focal_relative: f64,
    /// Principal-point error of the estimator's intrinsics, px.
    pub principal_point_px: f64,
}

impl Episode {
    /// The occlusion duration, s (0 without an occluder).
    pub fn occlusion_duration(&self) -> f64 {
        self.occlusion.map_or(0.0, |o| o.duration)
    }
}

/// The stream of episode `index`: ChaCha8 seeded with the campaign seed, on
/// stream `index`.
pub fn episode_rng(campaign_seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(campaign_seed);
    rng.set_stream(index as u64);
    rng
}

fn uniform(rng: &mut ChaCha8Rng, r: Range) -> f64 {
    let u: f64 = rng.random();
    if r[1] > r[0] {
        r[0] + (r[1] - r[0]) * u
    } else {
        r[0]
    }
}

/// Draws episode `index` of the campaign. The draws, in order: the true pose
/// (redrawn until every point projects into the image), the model error
/// (redrawn until every model point is at least [`MODEL_MIN_DEPTH`] in front),
/// the window, the occluder, the noise and calibration levels, the run seed.
///
/// # Errors
///
/// [`SimError::Invalid`] naming `pose` or `model` when `MAX_POSE_DRAWS` (1000) draws
/// in a row were rejected (the ranges leave the target out of view).
pub fn sample_episode(
    spec: &CampaignSpec,
    base: &Scenario,
    path: &Path,
    index: usize,
) -> Result<Episode, SimError> {
    let mut rng = episode_rng(spec.seed, index);
    let points = base.target.o_points();
    let cam = base.camera;
    let (lo, hi) = spec.pose_bounds(base);
    let bad = |key: &str, reason: String| SimError::Invalid {
        path: path.to_path_buf(),
        key: key.to_string(),
        reason,
    };
    let mut true_pose = None;
    for _ in 0..MAX_POSE_DRAWS {
        let mut x = [0.0; 6];
        for i in 0..6 {
            x[i] = uniform(&mut rng, [lo[i], hi[i]]);
        }
        let Ok(p) = Pose::from_vector6(&x) else {
            continue;
        };
        let in_view = points.iter().enumerate().all(|(i, o_p)| {
            project_point(&p, o_p, i)
                .is_ok_and(|(s, _)| cam.full_window().contains_pixel(&cam.to_pixel(&s)))
        });
        if in_view {
            true_pose = Some((x, p));
            break;
        }
    }
    let Some((c_m_o, pose)) = true_pose else {
        return Err(bad(
            "pose",
            format!(
                "episode {index}: {MAX_POSE_DRAWS} draws in a row left a target point out of the image"
            ),
        ));
    };
    let mut model = None;
    for _ in 0..MAX_POSE_DRAWS {
        let dt = uniform(&mut rng, spec.model.translation);
        let dr = uniform(&mut rng, spec.model.rotation);
        let seed: u64 = rng.random();
        let m =
            vs_robot::perturb_pose(&pose, dt, dr, seed).map_err(|e| bad("model", e.to_string()))?;
        if points
            .iter()
            .all(|o_p| m.transform_point(o_p).z >= MODEL_MIN_DEPTH)
        {
            let v = m.to_vector6();
            model = Some(([v[0], v[1], v[2], v[3], v[4], v[5]], dt, dr));
            break;
        }
    }
    let Some((model_c_m_o, dt, dr)) = model else {
        return Err(bad(
            "model",
            format!(
                "episode {index}: {MAX_POSE_DRAWS} draws in a row put a model point less than {MODEL_MIN_DEPTH} m in front of the camera"
            ),
        ));
    };
    let has_window = rng.random::<f64>() < spec.window.probability;
    let half = uniform(&mut rng, spec.window.half);
    let has_occluder = rng.random::<f64>() < spec.occlusion.probability;
    let start = uniform(&mut rng, spec.occlusion.start);
    let duration = uniform(&mut rng, spec.occlusion.duration);
    let side = match spec.occlusion.coverage {
        Coverage::Full => Side::Full,
        Coverage::Half => {
            [Side::Left, Side::Right, Side::Top, Side::Bottom][rng.random_range(0..4)]
        }
    };
    let pixel_sigma = uniform(&mut rng, spec.noise.pixel_sigma);
    let velocity_sigma = uniform(&mut rng, spec.noise.velocity_sigma);
    let focal_relative = uniform(&mut rng, spec.noise.focal_relative);
    let principal_point_px = uniform(&mut rng, spec.noise.principal_point_px);
    let run_seed: u64 = rng.random();
    let window_half = has_window.then_some(half);
    let goal_in_view = window_holds_goal(base, window_half, focal_relative, principal_point_px)
        .map_err(|e| bad("window", e))?;
    Ok(Episode {
        index,
        run_seed,
        c_m_o,
        model_c_m_o,
        model_translation_error: dt,
        model_rotation_error: dr,
        window_half,
        window_holds_goal: goal_in_view,
        occlusion: has_occluder.then_some(Occlusion {
            start,
            duration,
            side,
        }),
        pixel_sigma,
        velocity_sigma,
        focal_relative,
        principal_point_px,
    })
}

/// Whether the window of half-size `half` (normalized, centred on the
/// principal point; `None`: the whole image) holds every desired feature
/// `s*` of every task of `base`, where the servo drives it: the law makes the
/// features it *believes* in equal to `s*`, i.e. it puts feature `i` on the
/// pixel `p_i = K_model s*_i` of the estimator's intrinsics (focal error
/// `focal_relative`, principal-point error `principal_point_px`, as the
/// episode's scenario sets them), and the sensor sees `p_i` only inside the
/// window in true pixels. A window that leaves some `p_i` outside makes the
/// goal unobservable: no run can converge on measured features there.
///
/// # Errors
///
/// A task's desired pose that does not project every point (the base's
/// validation refuses it first).
pub fn window_holds_goal(
    base: &Scenario,
    half: Option<f64>,
    focal_relative: f64,
    principal_point_px: f64,
) -> Result<bool, String> {
    let cam = base.camera;
    let window = match half {
        Some(h) => ImageWindow::centered_normalized(&cam, h, h).map_err(|e| e.to_string())?,
        None => cam.full_window(),
    };
    let model = CameraIntrinsics {
        px: cam.px * (1.0 + focal_relative),
        py: cam.py * (1.0 + focal_relative),
        u0: cam.u0 + principal_point_px,
        v0: cam.v0 + principal_point_px,
        ..cam
    };
    let points = base.target.o_points();
    for t in &base.tasks {
        let d = Pose::from_vector6(&t.desired_c_m_o).map_err(|e| e.to_string())?;
        for (i, o_p) in points.iter().enumerate() {
            let (s_star, _) = project_point(&d, o_p, i).map_err(|e| e.to_string())?;
            if !window.contains_pixel(&model.to_pixel(&s_star)) {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// The scenario of one episode run with one strategy: the base with the
/// episode's poses, window, occluder, noise, calibration and seed, the
/// strategy's scheme and missing-feature policy, and the campaign's frame limit
/// and threshold. The base's window, occluders and sheets are replaced (its
/// drop-out rate and its hand-eye calibration errors are kept).
///
/// # Errors
///
/// [`SimError::Invalid`] naming `occlusion` if the image size gives no valid
/// occluder rectangle.
pub fn episode_scenario(
    spec: &CampaignSpec,
    base: &Scenario,
    path: &Path,
    episode: &Episode,
    strategy: Strategy,
) -> Result<Scenario, SimError> {
    let mut scn = base.clone();
    scn.name = Some(format!("episode-{}-{}", episode.index, strategy.name()));
    scn.target.c_m_o = episode.c_m_o;
    scn.target.model_c_m_o = episode.model_c_m_o;
    scn.scheme = strategy.scheme(&spec.vvs);
    // the base's [filter] is for its filter strategies (a scenario run on
    // its own refuses a [filter] its scheme would ignore)
    if scn.scheme.correction != vs_predict::Correction::Filter {
        scn.filter = None;
    }
    scn.control.ibvs.missing = strategy.missing();
    scn.control.law = strategy.law();
    scn.stop.max_iterations = spec.max_frames;
    if let Some(eps) = spec.eps {
        scn.stop.eps = eps;
    }
    if let Some(r) = spec.stop.require_measured {
        scn.stop.require_measured = r;
    }
    scn.visibility.window = None;
    scn.visibility.window_normalized = episode.window_half.map(|h| [h, h]);
    scn.visibility.sheets.clear();
    scn.visibility.occluders.clear();
    if let Some(o) = episode.occlusion {
        let rect = o
            .side
            .rect(f64::from(base.camera.width), f64::from(base.camera.height))
            .map_err(|e| SimError::Invalid {
                path: path.to_path_buf(),
                key: "occlusion".to_string(),
                reason: e.to_string(),
            })?;
        scn.visibility.occluders.push(OccluderSpec {
            rect,
            t_start: o.start,
            t_end: o.start + o.duration,
        });
    }
    scn.noise.pixel_sigma = episode.pixel_sigma;
    scn.noise.velocity_sigma = episode.velocity_sigma;
    scn.noise.seed = episode.run_seed;
    scn.calibration.focal_relative = episode.focal_relative;
    scn.calibration.principal_point_px = episode.principal_point_px;
    Ok(scn)
}
