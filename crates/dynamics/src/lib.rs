//! contactroll dynamics: plant models, contact law, winding process, excitations, the
//! stepper and the recorder. The controller is the `contactroll-control` crate.

pub mod config;
pub mod contact;
pub mod cosim;
pub mod denormals;
pub mod distributed;
pub mod drive;
pub mod error;
pub mod exact;
pub mod excitation;
pub mod expm;
pub mod lumped;
pub mod lut;
pub mod operation;
pub mod parallel;
pub mod recorder;
pub mod simulation;
pub mod stepper;
pub mod winding;

pub use config::Config;
pub use error::CoreError;
pub use simulation::{BounceEvent, Simulation, Stats};
