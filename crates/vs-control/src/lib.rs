//! `vs-control`: placeholder, filled by its own issue.
