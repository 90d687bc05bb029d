//! The checks of a parsed scenario, one per table: every value in its domain
//! and under its bound ([`crate::scenario::limits`]), every error naming the
//! file and the key. The first failing check is reported, table by table in
//! the file's order.

use crate::error::SimError;
use crate::scenario::limits::*;
use crate::scenario::{ControlLaw, MeasurementMode, MeasurementSpec, RigSpec, Scenario};
use nalgebra::Vector3;
use std::path::Path;
use vs_geom::ImageWindow;

impl Scenario {
    /// What a scenario run on its own (`vs-sim run`, `vs-sim check`) must
    /// also satisfy: an `[mpc]` table is read only with `[control] law =
    /// "mpc"` (under the IBVS law it would be ignored without a word). A
    /// campaign's base may carry one for its `mpc` strategies.
    ///
    /// # Errors
    ///
    /// [`SimError::Invalid`] naming `mpc`; the same for `filter`: a `[filter]`
    /// table is read only with the filter correction (`scheme =
    /// "pose_pred_filter_corr"`), and a campaign's base may carry one for
    /// its filter strategies.
    pub fn check_stand_alone(&self, path: &Path) -> Result<(), SimError> {
        if self.filter.is_some() && self.scheme.correction != vs_predict::Correction::Filter {
            return Err(SimError::Invalid {
                path: path.to_path_buf(),
                key: "filter".to_string(),
                reason: format!(
                    "a [filter] table with scheme {}: the filter's parameters are read only \
                     with the filter correction (scheme = \"pose_pred_filter_corr\")",
                    self.scheme.name()
                ),
            });
        }
        if self.mpc.is_some() && self.control.law != ControlLaw::Mpc {
            return Err(SimError::Invalid {
                path: path.to_path_buf(),
                key: "mpc".to_string(),
                reason: format!(
                    "an [mpc] table with [control] law = \"{}\": the predictive controller's \
                     options are read only with law = \"mpc\"",
                    match self.control.law {
                        ControlLaw::Ibvs => "ibvs",
                        ControlLaw::Mpc => "mpc",
                    }
                ),
            });
        }
        Ok(())
    }

    /// Checks every table; `path` names the file in errors.
    pub(super) fn validate(&self, path: &Path) -> Result<(), SimError> {
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: path.to_path_buf(),
            key: key.to_string(),
            reason,
        };
        self.check_name(&bad, path)?;
        self.check_expect(&bad)?;
        self.check_camera(&bad)?;
        self.check_target(&bad)?;
        self.check_output(&bad)?;
        self.check_tasks(&bad)?;
        self.check_rig(&bad)?;
        self.check_visibility(&bad)?;
        self.check_noise(&bad)?;
        self.check_calibration(&bad)?;
        self.check_measurement(&bad, path)?;
        self.check_stop(&bad)?;
        self.scheme
            .validate()
            .map_err(|e| bad("scheme.correction", e.to_string()))?;
        self.check_filter(&bad)?;
        Ok(())
    }

    /// `[filter]`: every parameter in its domain, with the filter correction.
    fn check_filter(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if self.scheme.correction != vs_predict::Correction::Filter {
            return Ok(());
        }
        self.filter_config().validate().map_err(|e| {
            // vs-predict names its own fields; the file's keys are these
            let key = match &e {
                vs_predict::PredictError::InvalidParameter { what, .. } => match *what {
                    "filter velocity_sigma_v" => "filter.velocity_sigma",
                    "filter velocity_sigma_w" => "filter.angular_sigma",
                    "filter prior_sigma_t" => "filter.prior_translation",
                    "filter prior_sigma_r" => "filter.prior_rotation",
                    "filter period" => "period",
                    "filter gate" => "filter.gate",
                    "filter known_below" => "filter.known_below",
                    "filter lost_after" => "filter.lost_after",
                    _ => "filter.pixel_sigma",
                },
                _ => "filter",
            };
            bad(key, e.to_string())
        })
    }

    /// `name` (or the file's stem) and `period`.
    fn check_name(&self, bad: &Bad<'_>, path: &Path) -> Result<(), SimError> {
        if let Err(reason) = check_name(&self.run_name(path)) {
            let key = if self.name.is_some() {
                "name"
            } else {
                "name (absent: the file's stem names the run)"
            };
            return Err(bad(key, reason));
        }
        if !(self.period.is_finite() && (MIN_PERIOD_S..=MAX_PERIOD_S).contains(&self.period)) {
            return Err(bad(
                "period",
                // `{:e}`: `{}` writes 5e-324 with 323 zeros
                format!(
                    "{:e} s (must be finite, in [{MIN_PERIOD_S:e}, {MAX_PERIOD_S}] s)",
                    self.period
                ),
            ));
        }
        Ok(())
    }

    /// `[camera]`, and the image size the rendered path draws.
    fn check_camera(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        self.camera
            .validate()
            .map_err(|e| bad("camera", e.to_string()))?;
        let c = &self.camera;
        for (key, v, max) in [
            ("camera.px", c.px, MAX_FOCAL_PX),
            ("camera.py", c.py, MAX_FOCAL_PX),
            ("camera.u0", c.u0.abs(), MAX_PIXELS),
            ("camera.v0", c.v0.abs(), MAX_PIXELS),
        ] {
            check_max(bad, key, v, max, "px")?;
        }
        for (key, v) in [("camera.width", c.width), ("camera.height", c.height)] {
            if v > MAX_IMAGE_SIDE {
                return Err(bad(key, format!("{v} px (at most {MAX_IMAGE_SIDE})")));
            }
        }
        if self.measurement.mode == MeasurementMode::Rendered {
            let pixels = u64::from(c.width) * u64::from(c.height);
            if pixels > MAX_RENDERED_PIXELS {
                return Err(bad(
                    "camera.width",
                    format!(
                        "{} x {} = {pixels} px rendered per frame (at most {MAX_RENDERED_PIXELS} with \
                         measurement.mode = \"rendered\")",
                        c.width, c.height
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `[target]`: its points and its initial true and model poses.
    fn check_target(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if self.target.points.is_empty() {
            return Err(bad("target.points", "no point".to_string()));
        }
        check_count(bad, "target.points", self.target.points.len(), MAX_POINTS)?;
        for (i, p) in self.target.points.iter().enumerate() {
            check_vec3(bad, &format!("target.points[{i}]"), p, MAX_DISTANCE_M)?;
        }
        check_pose(bad, "target.c_m_o", &self.target.c_m_o)?;
        check_pose(bad, "target.model_c_m_o", &self.target.model_c_m_o)
    }

    /// `[output]`: the predictive controller's plans need that controller.
    fn check_output(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if !self.output.mpc_horizons.is_empty() && self.control.law != ControlLaw::Mpc {
            return Err(bad(
                "output.mpc_horizons",
                "draws the predictive controller's plans: needs [control] law = \"mpc\""
                    .to_string(),
            ));
        }
        check_count(
            bad,
            "output.mpc_horizons",
            self.output.mpc_horizons.len(),
            MAX_ITEMS,
        )
    }

    /// `[[task]]`: at least one, each a valid pose.
    fn check_tasks(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        if self.tasks.is_empty() {
            return Err(bad("task", "at least one [[task]] is needed".to_string()));
        }
        check_count(bad, "task", self.tasks.len(), MAX_ITEMS)?;
        for (i, t) in self.tasks.iter().enumerate() {
            check_pose(bad, &format!("task[{i}].desired_c_m_o"), &t.desired_c_m_o)?;
        }
        Ok(())
    }

    /// `[rig]`: the hand-eye or hand-target pose and the initial joints.
    fn check_rig(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        match &self.rig {
            RigSpec::FreeFlying => {}
            RigSpec::EyeInHand { q0, e_m_c, .. } => {
                check_pose(bad, "rig.e_m_c", e_m_c)?;
                check_joints(bad, q0)?;
            }
            RigSpec::EyeToHand { q0, e_m_o, .. } => {
                check_pose(bad, "rig.e_m_o", e_m_o)?;
                check_joints(bad, q0)?;
            }
        }
        Ok(())
    }

    /// The window, occluders, sheets and drop-out rate.
    fn check_visibility(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        let v = &self.visibility;
        if v.window.is_some() && v.window_normalized.is_some() {
            return Err(bad(
                "visibility.window_normalized",
                "give either `window` or `window_normalized`, not both".to_string(),
            ));
        }
        if let Some([hx, hy]) = v.window_normalized {
            for (i, h) in [hx, hy].into_iter().enumerate() {
                if !(h.is_finite() && h > 0.0 && h <= 1e3) {
                    return Err(bad(
                        &format!("visibility.window_normalized[{i}]"),
                        format!("{h} (a half-size: finite, > 0 and <= 1000)"),
                    ));
                }
            }
        }
        if let Some(w) = self
            .window()
            .map_err(|e| bad("visibility.window", e.to_string()))?
        {
            let key = if v.window.is_some() {
                "visibility.window"
            } else {
                "visibility.window_normalized"
            };
            check_rect(bad, key, &w)?;
            // the window must keep some of the image: an empty intersection
            // hides every feature in every frame
            let c = &self.camera;
            let (w_img, h_img) = (f64::from(c.width), f64::from(c.height));
            if !(w.u_max > 0.0 && w.u_min < w_img && w.v_max > 0.0 && w.v_min < h_img) {
                return Err(bad(
                    key,
                    format!(
                        "[{}, {}] x [{}, {}] px does not overlap the {} x {} image",
                        w.u_min, w.u_max, w.v_min, w.v_max, c.width, c.height
                    ),
                ));
            }
        }
        check_count(bad, "visibility.occluder", v.occluders.len(), MAX_ITEMS)?;
        for (i, o) in v.occluders.iter().enumerate() {
            check_rect(bad, &format!("visibility.occluder[{i}].rect"), &o.rect)?;
            check_times(
                bad,
                &format!("visibility.occluder[{i}]"),
                o.t_start,
                o.t_end,
            )?;
        }
        check_count(bad, "visibility.sheet", v.sheets.len(), MAX_ITEMS)?;
        for (i, sh) in v.sheets.iter().enumerate() {
            let key = format!("visibility.sheet[{i}]");
            check_vec3(bad, &format!("{key}.centre"), &sh.centre, MAX_DISTANCE_M)?;
            check_vec3(bad, &format!("{key}.half_u"), &sh.half_u, MAX_DISTANCE_M)?;
            check_vec3(bad, &format!("{key}.half_v"), &sh.half_v, MAX_DISTANCE_M)?;
            let u = Vector3::from(sh.half_u);
            let w = Vector3::from(sh.half_v);
            // below 1 micrometre a half extent is a degenerate sheet; the
            // sine of the angle between them below 1e-6 a degenerate one too
            // (the hit test divides by |u x v|)
            for (name, h) in [("half_u", u), ("half_v", w)] {
                if !(h.norm() >= 1e-6) {
                    return Err(bad(
                        &format!("{key}.{name}"),
                        format!("{h:?} has length {} m (must be >= 1e-6)", h.norm()),
                    ));
                }
            }
            if !(u.cross(&w).norm() >= 1e-6 * u.norm() * w.norm()) {
                return Err(bad(
                    &format!("{key}.half_v"),
                    "is parallel to half_u (the sheet has no area)".to_string(),
                ));
            }
            check_times(bad, &key, sh.t_start, sh.t_end)?;
        }
        if !(0.0..=1.0).contains(&v.dropout) {
            return Err(bad(
                "visibility.dropout",
                format!("{} (must be in [0, 1])", v.dropout),
            ));
        }
        Ok(())
    }

    /// `[noise]`.
    fn check_noise(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        check_max(
            bad,
            "noise.pixel_sigma",
            self.noise.pixel_sigma,
            MAX_PIXELS,
            "px",
        )?;
        check_max(
            bad,
            "noise.velocity_sigma",
            self.noise.velocity_sigma,
            MAX_VELOCITY_SIGMA,
            "m/s, rad/s",
        )
    }

    /// `[calibration]`: the pose errors and the intrinsics' errors.
    fn check_calibration(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        for (key, e) in [
            ("calibration.e_m_c", self.calibration.e_m_c),
            ("calibration.e_m_o", self.calibration.e_m_o),
            ("calibration.b_m_c", self.calibration.b_m_c),
        ] {
            check_max(
                bad,
                &format!("{key}.translation"),
                e.translation,
                MAX_DISTANCE_M,
                "m",
            )?;
            check_max(
                bad,
                &format!("{key}.rotation"),
                e.rotation,
                MAX_ANGLE_RAD,
                "rad",
            )?;
        }
        let f = self.calibration.focal_relative;
        if !(f.is_finite() && f > -0.5 && f <= MAX_FOCAL_RELATIVE) {
            return Err(bad(
                "calibration.focal_relative",
                format!("{f} (must be finite, > -0.5 and <= {MAX_FOCAL_RELATIVE})"),
            ));
        }
        let pp = self.calibration.principal_point_px;
        if !(pp.is_finite() && pp.abs() <= MAX_PIXELS) {
            return Err(bad(
                "calibration.principal_point_px",
                format!("{pp} (must be finite, |value| <= {MAX_PIXELS} px)"),
            ));
        }
        Ok(())
    }

    /// `[measurement]`: the rendered path's dots, gates, noise and clutter.
    fn check_measurement(&self, bad: &Bad<'_>, path: &Path) -> Result<(), SimError> {
        let m = &self.measurement;
        m.validate(path)?;
        check_count(bad, "measurement.clutter", m.clutter.len(), MAX_POINTS)?;
        check_count(
            bad,
            "measurement.clutter_px",
            m.clutter_px.len(),
            MAX_POINTS,
        )?;
        for (i, p) in m.clutter.iter().enumerate() {
            check_vec3(bad, &format!("measurement.clutter[{i}]"), p, MAX_DISTANCE_M)?;
        }
        for (i, p) in m.clutter_px.iter().enumerate() {
            check_vec3(bad, &format!("measurement.clutter_px[{i}]"), p, MAX_PIXELS)?;
        }
        Ok(())
    }

    /// `expect`: at least one label, each an outcome's, none twice.
    fn check_expect(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        let Some(labels) = &self.expect else {
            return Ok(());
        };
        if labels.is_empty() {
            return Err(bad(
                "expect",
                "an empty list (give at least one outcome label)".into(),
            ));
        }
        let known = crate::record::outcome::RunOutcome::LABELS;
        for (i, l) in labels.iter().enumerate() {
            let key = if labels.len() == 1 {
                "expect".to_string()
            } else {
                format!("expect[{i}]")
            };
            if !known.contains(&l.as_str()) {
                return Err(bad(
                    &key,
                    format!("unknown outcome `{l}` (one of {})", known.join(", ")),
                ));
            }
            if labels[..i].contains(l) {
                return Err(bad(&key, format!("`{l}` is listed twice")));
            }
        }
        Ok(())
    }

    /// `[stop]`: the law's rule, the truth tolerances and the frame bound.
    fn check_stop(&self, bad: &Bad<'_>) -> Result<(), SimError> {
        let stop = &self.stop;
        stop.rule()
            .validate()
            .map_err(|e| bad("stop", e.to_string()))?;
        for (key, v) in [
            ("stop.true_error", stop.true_error),
            ("stop.pose_m", stop.pose_m),
            ("stop.pose_rad", stop.pose_rad),
        ] {
            if !(v > 0.0) {
                return Err(bad(
                    key,
                    format!("{v} (must be > 0; infinity disables the check)"),
                ));
            }
        }
        if stop.max_iterations > MAX_FRAMES {
            return Err(bad(
                "stop.max_iterations",
                format!("{} frames (at most {MAX_FRAMES})", stop.max_iterations),
            ));
        }
        if stop.unconfirmed_wait > MAX_FRAMES {
            return Err(bad(
                "stop.unconfirmed_wait",
                format!("{} frames (at most {MAX_FRAMES})", stop.unconfirmed_wait),
            ));
        }
        Ok(())
    }
}

impl MeasurementSpec {
    /// Checks the values (`path` names the file in errors).
    pub fn validate(&self, path: &Path) -> Result<(), SimError> {
        let bad = |key: &str, reason: String| SimError::Invalid {
            path: path.to_path_buf(),
            key: format!("measurement.{key}"),
            reason,
        };
        for (key, v, min_exclusive) in [
            ("dot_radius", self.dot_radius, true),
            ("gate_px", self.gate_px, true),
            ("ambiguity_px", self.ambiguity_px, false),
            ("image_noise_sigma", self.image_noise_sigma, false),
        ] {
            let ok = v.is_finite() && if min_exclusive { v > 0.0 } else { v >= 0.0 };
            if !ok {
                let dom = if min_exclusive { "> 0" } else { ">= 0" };
                return Err(bad(key, format!("{v} (must be finite and {dom})")));
            }
        }
        // vs-vision's bound on the gate (its assignment squares it): a gate of
        // 1e300 passed here and every frame's association then failed
        for (key, v) in [
            ("gate_px", self.gate_px),
            ("ambiguity_px", self.ambiguity_px),
        ] {
            if v > vs_vision::MAX_GATE_PX {
                return Err(bad(
                    key,
                    format!("{v} px (at most {:e})", vs_vision::MAX_GATE_PX),
                ));
            }
        }
        if self.image_noise_sigma >= 40.0 {
            return Err(bad(
                "image_noise_sigma",
                format!("{} (must be < 40 gray levels)", self.image_noise_sigma),
            ));
        }
        let n = Vector3::from(self.dot_normal);
        if !(n.iter().all(|v| v.is_finite()) && n.norm() > 1e-12) {
            return Err(bad(
                "dot_normal",
                format!("{:?} (zero or not finite)", self.dot_normal),
            ));
        }
        for (i, c) in self.clutter.iter().enumerate() {
            if !c.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    &format!("clutter[{i}]"),
                    format!("{c:?} is not finite"),
                ));
            }
        }
        for (i, c) in self.clutter_px.iter().enumerate() {
            if !(c.iter().all(|v| v.is_finite()) && c[2] > 0.0) {
                return Err(bad(
                    &format!("clutter_px[{i}]"),
                    format!("{c:?} (finite [u, v, radius], radius > 0)"),
                ));
            }
        }
        Ok(())
    }
}

type Bad<'a> = dyn Fn(&str, String) -> SimError + 'a;

/// `0 <= v <= max` and finite.
fn check_max(bad: &Bad<'_>, key: &str, v: f64, max: f64, unit: &str) -> Result<(), SimError> {
    if v.is_finite() && (0.0..=max).contains(&v) {
        Ok(())
    } else {
        Err(bad(
            key,
            format!("{v} (must be finite, >= 0 and <= {max} {unit})"),
        ))
    }
}

fn check_count(bad: &Bad<'_>, key: &str, n: usize, max: usize) -> Result<(), SimError> {
    if n <= max {
        Ok(())
    } else {
        Err(bad(key, format!("{n} entries (at most {max})")))
    }
}

/// Finite components of magnitude at most `max`.
fn check_vec3(bad: &Bad<'_>, key: &str, p: &[f64; 3], max: f64) -> Result<(), SimError> {
    if p.iter().all(|v| v.is_finite() && v.abs() <= max) {
        Ok(())
    } else {
        Err(bad(
            key,
            format!("{p:?} (components must be finite, |value| <= {max})"),
        ))
    }
}

/// A pose `(t, theta u)`: finite, `|t_i| <= MAX_DISTANCE_M`, `|theta u| <=
/// MAX_ANGLE_RAD` (the norm, not only the components: theta u = (1e300, 0, 0)
/// has finite components and no rotation matrix).
fn check_pose(bad: &Bad<'_>, key: &str, x: &[f64; 6]) -> Result<(), SimError> {
    if let Some(i) = (0..6).find(|&i| !x[i].is_finite()) {
        return Err(bad(
            &format!("{key}[{i}]"),
            format!("{} is not finite", x[i]),
        ));
    }
    if let Some(i) = (0..3).find(|&i| x[i].abs() > MAX_DISTANCE_M) {
        return Err(bad(
            &format!("{key}[{i}]"),
            format!("{} m (|translation| at most {MAX_DISTANCE_M} m)", x[i]),
        ));
    }
    let angle = x[3].hypot(x[4]).hypot(x[5]);
    if !(angle <= MAX_ANGLE_RAD) {
        return Err(bad(
            key,
            format!("|theta u| = {angle} rad (at most 2 pi = {MAX_ANGLE_RAD})"),
        ));
    }
    vs_geom::Pose::from_vector6(x).map_err(|e| bad(key, e.to_string()))?;
    Ok(())
}

fn check_joints(bad: &Bad<'_>, q0: &[f64]) -> Result<(), SimError> {
    check_count(bad, "rig.q0", q0.len(), MAX_ITEMS)?;
    if let Some(i) = q0.iter().position(|q| !(q.is_finite() && q.abs() <= 1e3)) {
        return Err(bad(
            &format!("rig.q0[{i}]"),
            format!("{} (must be finite, |q| <= 1000)", q0[i]),
        ));
    }
    Ok(())
}

/// A rectangle of pixels: finite, `min < max`, inside `+-MAX_PIXELS`.
fn check_rect(bad: &Bad<'_>, key: &str, w: &ImageWindow) -> Result<(), SimError> {
    w.validate().map_err(|e| bad(key, e.to_string()))?;
    if [w.u_min, w.u_max, w.v_min, w.v_max]
        .iter()
        .any(|v| v.abs() > MAX_PIXELS)
    {
        return Err(bad(key, format!("a corner is beyond {MAX_PIXELS} px")));
    }
    Ok(())
}

/// `t_start` finite and >= 0, `t_end` > `t_start` (infinite: never ends).
fn check_times(bad: &Bad<'_>, key: &str, t_start: f64, t_end: f64) -> Result<(), SimError> {
    if !(t_start.is_finite() && t_start >= 0.0) {
        return Err(bad(
            &format!("{key}.t_start"),
            format!("{t_start} (must be finite and >= 0)"),
        ));
    }
    if !(t_end > t_start) {
        return Err(bad(
            &format!("{key}.t_end"),
            format!("{t_end} (must be > t_start = {t_start}, or absent: never)"),
        ));
    }
    Ok(())
}
