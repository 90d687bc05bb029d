//! The record of a run: the per-frame log and the summary ([`log`]), how the
//! run ended ([`outcome`]), where the frames go as they are simulated
//! ([`sink`]) and what the rendered measurement path did
//! ([`vision_summary`]). The loop ([`crate::sim`]) fills it; the outputs
//! ([`crate::figures`], [`crate::report`], [`crate::campaign`]) read it.

pub mod log;
pub mod outcome;
pub mod sink;
pub mod vision_summary;
