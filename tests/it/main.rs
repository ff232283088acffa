//! The integration tests, one module per concept, in one test binary: the crate and its
//! dependencies are linked once, and every test shares one pool of threads.
//!
//! `cargo test` runs them all; `cargo test --test it margins::` runs one concept's module,
//! `cargo test --test it -- --list` lists every test.

mod common;

mod architecture;
mod browser;
mod cli;
mod convex;
mod discretize;
mod edges;
mod eig;
mod expm;
mod export;
mod figures;
mod format;
mod fuzz;
mod hostile;
mod inverse;
mod lqg;
mod lqr;
mod margins;
mod metrics;
mod poly;
mod reachability;
mod realism;
mod redraw;
mod report_atlas;
mod report_export;
mod report_paper;
mod report_robustness;
mod riccati;
mod robust;
mod robust_tune;
mod safety;
mod schema;
mod shard;
mod simulation;
mod store;
mod study;
mod sweep;
mod tune;
mod zeros;
