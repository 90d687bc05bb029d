//! `vs-robot`: placeholder, filled by its own issue.
