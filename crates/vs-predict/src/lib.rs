//! `vs-predict`: placeholder, filled by its own issue.
