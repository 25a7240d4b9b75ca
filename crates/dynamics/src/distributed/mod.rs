//! The distributed model (DESIGN.md §2, paper Fig. 4/5/8, docs/distributed.md): contact roll
//! and mill roll as Euler–Bernoulli beams along the width, the wound film between them as a
//! unilateral line foundation lumped to the nodes, bearings, two sliders, two drives and two
//! C-frames.

pub mod beam;
pub mod closed_step;
pub mod config;
pub mod linalg;
pub mod linearise;
pub mod model;
pub mod plant;
pub mod reduction;
pub mod rotating;
pub mod section;
pub mod simulation;
pub mod statics;

#[cfg(test)]
mod dynamics_tests;
#[cfg(test)]
mod tests;

pub use config::DistributedConfig;
pub use model::Winder;
pub use statics::{static_equilibrium, StaticSolution};
