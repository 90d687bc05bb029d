//! The outputs on disk: a run's directory ([`run_dir`]: `log.csv`,
//! `summary.json`, `scenario.toml`, the figures), the suite's comparison
//! table and HTML index ([`suite`]), both written through the atomic-write
//! helpers ([`atomic`]), which a signal never leaves half-written
//! ([`interrupt`]).

pub mod atomic;
pub mod interrupt;
pub mod run_dir;
pub mod suite;
