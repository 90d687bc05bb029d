//! `vs-sim`: placeholder, filled by its own issue.
