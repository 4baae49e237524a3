//! f64 reference renderer (in progress).
