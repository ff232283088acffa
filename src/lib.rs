//! # bauv — yaw-plane control design for a biorobotic AUV with flapping pectoral fins
//!
//! The fins flap at a fixed frequency f; their bias angle β, held over T* = n_s/f, steers the
//! vehicle. This crate turns the CFD-based Fourier fin model into an exact discrete-time
//! design model, finds the zeros of its pulse transfer function, designs the optimal (LQR
//! with integral action) and inverse (trajectory-tracking) controllers, and simulates them
//! with the true intersample motion.
//!
//! Layers, bottom up: [`expm`] and [`riccati`] work on bare matrices; [`vehicle`] and [`fin`]
//! hold the paper's model (Eqs. 1–9); [`mod@discretize`] (Eqs. 10–13) and [`transfer`] (Eq. 21)
//! build the design model; [`control`] designs controllers (Eqs. 14–33); [`sim`] closes the
//! loop on the continuous plant and measures the set-point step ([`sim::step`], with the fast
//! sampled-loop evaluator [`sim::affine`]), [`metrics`] the tracking; [`analysis`] bundles one
//! design point; [`tune`] finds LQR weights that meet step-response specs, with the LPs and
//! QPs of [`convex`].
//!
//! Above them, studies run as compute → store → render ([`run_study`] → [`store`] →
//! [`write_report`]): a [`Study`] (a validated study file) becomes [`Results`] (plain numbers,
//! one variant per kind, each kind a folder of [`kinds`]), which [`report`] and [`figures`]
//! present;
//! [`redraw`] re-renders a report from its stored results. `ARCHITECTURE.md` maps where each
//! concern lives.
//!
//! Features: `report` (on by default) holds the rendering, [`report`] and [`figures`] with
//! their tera and plotters dependencies; `cli` (on by default) the dependencies of the `bauv`
//! binary, whose command line lives in the binary's own modules (`src/cli/`). Without them
//! the library computes and stores everything
//! (`cargo build --lib --no-default-features`).
//!
//! Start with the facade re-exported here: [`DesignSpec`] → [`DesignPoint`] (one design
//! point: the discrete model, G(z) with its zeros, the LQR gain with its status),
//! [`DesignSummary`] (what `bauv analyze` prints), [`OperatingPoint`] (the (f, n_s, d_cg)
//! a model is discretized and simulated at), [`StepSpec`] (the set-point step and how
//! it is judged), [`Study`] → [`run_study`] → [`Results`] → [`write_report`] / [`redraw`],
//! and [`Error`] (one variant per failure family: a bad value, a request over a limit, a
//! design without a stabilizing solution, an output that failed).
//!
//! ```
//! use bauv::{DesignSpec, Error, Results, Study, run_study};
//!
//! // One design point: 6 Hz, fins at the centre of gravity, β switched every 4 fin periods.
//! let spec = DesignSpec { freq: 6.0, d_cg: 0.0, n_s: 4, ..DesignSpec::default() };
//! let point = spec.analyze().unwrap();
//! let mut zeros: Vec<f64> = point.transfer.zeros.iter().map(|z| z.re).collect();
//! zeros.sort_by(f64::total_cmp);
//! assert!((zeros[0] + 1.6813).abs() < 1e-4 && (zeros[1] - 0.0331).abs() < 1e-4);
//! assert!(!point.transfer.is_minimum_phase());
//! let k = point.lqr.unwrap().gain;
//! assert!((k[0] - 0.284009).abs() < 1e-5);
//! // The same model from the design point alone.
//! let model = bauv::discretize(&spec.plant().unwrap(), &spec.fins, spec.operating_point()).unwrap();
//! assert_eq!(model.A_d, point.model.A_d);
//!
//! // A value the model cannot use is an error naming the field and the value.
//! let bad = DesignSpec { freq: -1.0, ..spec.clone() }.analyze().unwrap_err();
//! assert!(matches!(bad, Error::InvalidParameter { .. }) && bad.field() == "freq");
//!
//! // A study file, validated as it is parsed, run into plain results.
//! let text = r#"{"name": "demo", "kind": "sweep", "sweep": {
//!     "freq": [6, 8], "d_cg": [0, 0.15], "n_s": [4], "boundary_freq_count": 3,
//!     "trajectory_freqs": [8], "trajectory_dcgs": [0], "tradeoff_n_s": [4],
//!     "duration": 10}}"#;
//! let study = Study::parse(text, "demo.json".as_ref()).unwrap();
//! let Results::Sweep(atlas) = run_study(&study).unwrap() else { unreachable!() };
//! assert_eq!(atlas.maps.len(), 1);
//! ```
#![warn(missing_docs)]

pub mod analysis;
pub mod control;
pub mod convex;
pub mod discretize;
pub mod eig;
pub mod error;
pub mod expm;
pub mod export;
pub mod feedback;
#[cfg(feature = "report")]
pub mod figures;
pub mod fin;
pub mod kinds;
pub mod margins;
pub mod metrics;
pub mod poly;
pub mod reachability;
#[cfg(feature = "report")]
pub mod report;
pub mod riccati;
pub mod robust;
#[cfg(feature = "schema")]
pub mod schema;
pub mod shard;
pub mod sim;
pub mod simulate;
pub mod sizing;
pub mod store;
pub mod stream;
pub mod study;
pub mod sweep;
pub mod trace;
pub mod transfer;
pub mod tune;
pub mod vehicle;

// The facade: the types and functions most uses need. Everything else lives in the modules
// above, named by what they hold.
pub use analysis::{DesignPoint, DesignSpec, DesignSummary};
pub use control::lqr::LqrWeights;
pub use discretize::{DiscreteModel, OperatingPoint, PeriodMap, discretize};
pub use error::{Error, Result};
pub use fin::FinData;
pub use kinds::{Results, StudyKind};
#[cfg(feature = "report")]
pub use report::{redraw, write_report};
pub use sim::step::StepSpec;
pub use study::{Study, run_study};
pub use transfer::PulseTransfer;
pub use vehicle::{Vehicle, YawModel};
