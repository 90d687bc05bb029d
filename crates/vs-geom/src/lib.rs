//! vs-geom
