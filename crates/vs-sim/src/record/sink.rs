//! Where a run's frames go as they are produced ([`FrameSink`]): nowhere, a
//! vector, `log.csv` row by row, a bounded copy for the figures, the
//! campaign's outage counts. A run's memory does not grow with its length
//! unless the caller keeps every frame (a `Vec`).

use crate::error::SimError;
use crate::record::log::{FrameRecord, frame_row, header};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Receives each frame of a run once, in order, right after it is simulated.
pub trait FrameSink {
    /// One frame. An error ends the run with that error.
    ///
    /// # Errors
    ///
    /// The sink's own (a write error naming the file).
    fn frame(&mut self, frame: &FrameRecord) -> Result<(), SimError>;
}

/// Keeps nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct Discard;

impl FrameSink for Discard {
    fn frame(&mut self, _: &FrameRecord) -> Result<(), SimError> {
        Ok(())
    }
}

/// Keeps every frame (memory grows with the run: about 450 bytes a frame for
/// 4 points).
impl FrameSink for Vec<FrameRecord> {
    fn frame(&mut self, frame: &FrameRecord) -> Result<(), SimError> {
        self.push(frame.clone());
        Ok(())
    }
}

/// Both sinks, in order.
pub struct Tee<'a>(pub &'a mut dyn FrameSink, pub &'a mut dyn FrameSink);

impl FrameSink for Tee<'_> {
    fn frame(&mut self, frame: &FrameRecord) -> Result<(), SimError> {
        self.0.frame(frame)?;
        self.1.frame(frame)
    }
}

/// Writes `log.csv` as the frames come: the header at creation, one row per
/// frame, flushed by [`CsvSink::finish`].
pub struct CsvSink<W: Write> {
    out: csv::Writer<W>,
    row: Vec<String>,
    path: PathBuf,
}

impl<W: Write> std::fmt::Debug for CsvSink<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvSink")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl CsvSink<std::io::BufWriter<std::fs::File>> {
    /// Creates `path` (a new file: an existing one is an error) and writes the
    /// header of a log of `n` features and `joints` joints, with the filter's
    /// columns when `filter` ([`header`]).
    ///
    /// # Errors
    ///
    /// [`SimError::Io`] or [`SimError::Output`] naming the file.
    pub fn create(path: &Path, n: usize, joints: usize, filter: bool) -> Result<Self, SimError> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| SimError::write_io(path, e))?;
        Self::new(std::io::BufWriter::new(file), path, n, joints, filter)
    }
}

impl<W: Write> CsvSink<W> {
    /// Writes the header of a log of `n` features and `joints` joints (and
    /// the filter's columns when `filter`) to `w`; `path` names it in errors.
    ///
    /// # Errors
    ///
    /// [`SimError::Output`] naming `path`.
    pub fn new(w: W, path: &Path, n: usize, joints: usize, filter: bool) -> Result<Self, SimError> {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(header(n, joints, filter))
            .map_err(|e| output_error(path, &e))?;
        Ok(Self {
            out,
            row: Vec::new(),
            path: path.to_path_buf(),
        })
    }

    /// Flushes the rows; returns the writer.
    ///
    /// # Errors
    ///
    /// [`SimError::Output`] naming the file.
    pub fn finish(self) -> Result<W, SimError> {
        let path = self.path;
        self.out.into_inner().map_err(|e| SimError::Output {
            path,
            reason: e.error().to_string(),
        })
    }
}

fn output_error(path: &Path, e: &csv::Error) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

impl<W: Write> FrameSink for CsvSink<W> {
    fn frame(&mut self, frame: &FrameRecord) -> Result<(), SimError> {
        frame_row(frame, &mut self.row);
        self.out
            .write_record(&self.row)
            .map_err(|e| output_error(&self.path, &e))
    }
}

/// At most `max` frames, evenly spread over the run: every `stride`-th frame
/// is kept, and when `max` are kept every second one is dropped and the
/// stride doubles. The first frame is always kept; the last one is kept by
/// [`Decimated::into_frames`]. Memory is bounded by `max` frames whatever the
/// run's length.
#[derive(Clone, Debug)]
pub struct Decimated {
    frames: Vec<FrameRecord>,
    last: Option<FrameRecord>,
    stride: usize,
    max: usize,
    seen: usize,
}

impl Decimated {
    /// Keeps at most `max` (>= 2) frames.
    pub fn new(max: usize) -> Self {
        Self {
            frames: Vec::new(),
            last: None,
            stride: 1,
            max: max.max(2),
            seen: 0,
        }
    }

    /// The kept frames in order, the last frame of the run included.
    pub fn into_frames(mut self) -> Vec<FrameRecord> {
        if let Some(last) = self.last
            && self.frames.last().is_none_or(|f| f.k != last.k)
        {
            self.frames.push(last);
        }
        self.frames
    }
}

impl FrameSink for Decimated {
    fn frame(&mut self, frame: &FrameRecord) -> Result<(), SimError> {
        if self.seen.is_multiple_of(self.stride) {
            if self.frames.len() >= self.max {
                // keep frames 0, 2 stride, 4 stride, ...
                let mut i = 0;
                self.frames.retain(|_| {
                    i += 1;
                    (i - 1) % 2 == 0
                });
                self.stride *= 2;
            }
            if self.seen.is_multiple_of(self.stride) {
                self.frames.push(frame.clone());
            }
        }
        match &mut self.last {
            Some(l) => l.clone_from(frame),
            None => self.last = Some(frame.clone()),
        }
        self.seen += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vs_geom::{ImagePoint, Twist};

    fn frame(k: usize) -> FrameRecord {
        FrameRecord {
            k,
            t: k as f64,
            s: vec![ImagePoint::default()],
            measured: vec![true],
            s_true: vec![ImagePoint::default()],
            z_true: vec![1.0],
            z_model: vec![1.0],
            c_v: Twist::zero(),
            c_m_o: [0.0; 6],
            err_norm: 0.0,
            task: 0,
            pose_corrected: false,
            q: Vec::new(),
            q_dot: Vec::new(),
            filter: None,
        }
    }

    #[test]
    fn decimation_is_bounded_and_even() {
        for n in [1usize, 5, 16, 17, 1000, 100_000] {
            let mut d = Decimated::new(16);
            for k in 0..n {
                d.frame(&frame(k)).unwrap_or_else(|e| panic!("{e}"));
                assert!(d.frames.len() <= 16);
            }
            let kept = d.into_frames();
            assert!(kept.len() <= 17, "{n}: {}", kept.len());
            assert_eq!(kept[0].k, 0);
            assert_eq!(kept.last().map(|f| f.k), Some(n - 1));
            // evenly spaced but for the last
            let steps: Vec<usize> = kept.windows(2).map(|w| w[1].k - w[0].k).collect();
            if steps.len() > 1 {
                assert!(
                    steps[..steps.len() - 1].iter().all(|s| *s == steps[0]),
                    "{steps:?}"
                );
            }
        }
    }
}
