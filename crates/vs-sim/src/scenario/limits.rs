//! The bounds on every input that sizes an allocation, a loop or a number
//! written to the outputs (`docs/limits.md`). A value above its bound is
//! refused before anything runs, with an error naming the file, the key, the
//! value and the bound.
//!
//! The magnitudes keep every product the simulation forms (pixel = u0 + px x,
//! twists, integrated poses, noise draws) far from overflow: with every bound
//! below 1e7 and the few products of them the loop forms, no intermediate
//! exceeds about 1e30, and no output can be `inf` or `NaN` from the input alone.

/// Largest scenario or campaign file, bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Most frames of a run (`stop.max_iterations`, campaign `max_frames`). The
/// log is streamed to disk, so memory does not grow with it; the bound keeps a
/// run's time and its `log.csv` (about 300 bytes per frame for 4 points)
/// finite.
pub const MAX_FRAMES: usize = 1_000_000;

/// Most target points (and clutter dots): sizes every per-frame buffer.
pub const MAX_POINTS: usize = 256;

/// Most tasks, occluders or sheets of a scenario.
pub const MAX_ITEMS: usize = 256;

/// Largest translation component of any pose or point, and largest
/// calibration translation error, m.
pub const MAX_DISTANCE_M: f64 = 1.0e3;

/// Largest `|theta u|` of any pose, rad (a rotation angle is at most pi; up to
/// 2 pi is accepted for angles written past pi).
pub const MAX_ANGLE_RAD: f64 = 2.0 * std::f64::consts::PI;

/// Longest frame period, s.
pub const MAX_PERIOD_S: f64 = 10.0;

/// Shortest frame period, s: a 1 MHz loop, far faster than any camera. The
/// loop divides by the period (`1 / tau` of a displacement over a frame); a
/// subnormal period (`5e-324`) made it `inf` and the logged twist NaN.
pub const MIN_PERIOD_S: f64 = 1e-6;

/// Largest pixel noise, principal-point error or pixel coordinate of a
/// window, occluder or clutter blob, px.
pub const MAX_PIXELS: f64 = 1.0e5;

/// Largest focal length px, py, px.
pub const MAX_FOCAL_PX: f64 = 1.0e6;

/// Largest image side (`camera.width`, `camera.height`), px.
pub const MAX_IMAGE_SIDE: u32 = 65_536;

/// Most pixels of a rendered image (`measurement.mode = "rendered"`): 4096 x
/// 4096.
pub const MAX_RENDERED_PIXELS: u64 = 4096 * 4096;

/// Largest velocity noise, m/s and rad/s.
pub const MAX_VELOCITY_SIGMA: f64 = 10.0;

/// Largest relative focal error of the estimator's intrinsics.
pub const MAX_FOCAL_RELATIVE: f64 = 10.0;

/// Most Gauss-Newton (VVS) iterations per frame of the pose correction.
pub const MAX_CORRECTION_ITERATIONS: usize = vs_predict::MAX_CORRECTION_ITERATIONS;

/// Most episodes of a campaign (the rows are kept in memory for the
/// aggregate: at most this times the number of strategies).
pub const MAX_EPISODES: usize = 100_000;

/// Most occlusion-duration bins of a campaign.
pub const MAX_DURATION_BINS: usize = 1000;

/// Most worker threads (`--threads`).
pub const MAX_THREADS: usize = 256;

/// Most frames of a run kept in memory for its figures: beyond it, every
/// second kept frame is dropped and the stride doubles (the log keeps every
/// frame).
pub const MAX_FIGURE_FRAMES: usize = 8192;

/// Refuses what is not a regular file (a FIFO, a device, a directory)
/// before it is opened: `open` on a FIFO without a writer blocks forever.
pub(crate) fn check_regular_file(path: &std::path::Path) -> Result<(), crate::error::SimError> {
    let meta = std::fs::metadata(path).map_err(|e| crate::error::SimError::io(path, e))?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(crate::error::SimError::Io {
            path: path.to_path_buf(),
            op: "read",
            source: std::io::Error::other("not a regular file"),
        })
    }
}

/// Reads a text file of at most [`MAX_FILE_BYTES`] (a regular file only:
/// [`check_regular_file`]).
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, crate::error::SimError> {
    use std::io::Read as _;
    check_regular_file(path)?;
    let file = std::fs::File::open(path).map_err(|e| crate::error::SimError::io(path, e))?;
    let mut text = String::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| crate::error::SimError::io(path, e))?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(crate::error::SimError::Invalid {
            path: path.to_path_buf(),
            key: "(file)".to_string(),
            reason: format!("larger than {MAX_FILE_BYTES} bytes"),
        });
    }
    Ok(text)
}

/// Longest run or campaign name, bytes.
pub const MAX_NAME_BYTES: usize = 128;

/// The files a suite writes beside its run directories (`OUT/summary.json`,
/// `OUT/index.html`): no run may take their names.
pub const SUITE_FILES: [&str; 2] = ["summary.json", "index.html"];

/// At most this many characters of a bad name are echoed in a message (a
/// name of 131 KB was echoed whole).
const SHOWN_CHARS: usize = 64;

/// `name` as a message shows it: escaped, and cut after [`SHOWN_CHARS`]
/// characters with the count of the rest.
pub(crate) fn shown(name: &str) -> String {
    let n = name.chars().count();
    if n <= SHOWN_CHARS {
        return name.escape_debug().to_string();
    }
    let head: String = name.chars().take(SHOWN_CHARS).collect();
    format!(
        "{}... ({} more characters)",
        head.escape_debug(),
        n - SHOWN_CHARS
    )
}

/// Checks that `name` (a run or a campaign) can name a directory inside
/// `--out` and nothing else:
/// not empty, at most [`MAX_NAME_BYTES`] bytes, not starting with `.` (so not
/// `.`, `..` nor a hidden name, which the temporary directories use), without
/// `/`, `\`, `:` or control characters (so not an absolute path nor a path of
/// several components). Returns why not.
pub fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("the name is empty".to_string());
    }
    if name.len() > MAX_NAME_BYTES {
        return Err(format!(
            "the name has {} bytes (at most {MAX_NAME_BYTES})",
            name.len()
        ));
    }
    if name.starts_with('.') {
        return Err(format!(
            "`{}` starts with `.` (`.`, `..` and hidden names are refused)",
            shown(name)
        ));
    }
    if SUITE_FILES.contains(&name) {
        return Err(format!(
            "`{name}` is the name of a file the suite writes beside its runs ({})",
            SUITE_FILES.join(", ")
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| matches!(c, '/' | '\\' | ':') || c.is_control())
    {
        return Err(format!(
            "`{}` contains {c:?} (a name is one path component: no `/`, `\\`, `:` or control character)",
            shown(name)
        ));
    }
    let mut parts = std::path::Path::new(name).components();
    match (parts.next(), parts.next()) {
        (Some(std::path::Component::Normal(_)), None) => Ok(()),
        _ => Err(format!("`{}` is not a single path component", shown(name))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_one_plain_component() {
        assert!(check_name("paper-a reference_2").is_ok());
        for bad in [
            "",
            ".",
            "..",
            "../escaped",
            "/tmp/x",
            "a/b",
            ".hidden",
            "a\\b",
            "c:x",
        ] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
        assert!(check_name(&"a".repeat(MAX_NAME_BYTES)).is_ok());
        assert!(check_name(&"a".repeat(MAX_NAME_BYTES + 1)).is_err());
    }
}
