//! Deliberately empty: this crate exists for its `Cargo.toml`, which pins the features of shared
//! dependencies so that building one binary and then the whole workspace compiles them once.
