//! The pneumatic feeding drive: a cylinder (or bellows: a cylinder without rod) on the frame,
//! chamber A fed by a pressure regulator (first order toward the pressure that makes the
//! force set point), air compliance from the chamber volumes (polytropic), seal friction on
//! the piston, and damping by a separate damper cylinder with an orifice (or none). Its
//! damping is fixed by that hardware: the electronic damping constant does not act.

use super::cylinder::{Cylinder, Medium};
use crate::config::DriveConfig;

pub fn cylinder(d: &DriveConfig) -> Cylinder {
    let mut c = Cylinder::new(
        d,
        Medium::Air {
            polytropic_index: d.polytropic_index,
        },
        d.regulator_conductance,
        d.regulator_time_constant,
    );
    c.damping = d.damper_damping;
    c.leakage = 0.0;
    c
}
