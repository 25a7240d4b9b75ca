//! The hydraulic feeding drive: a cylinder with oil compliance (bulk modulus β, the chamber
//! volumes), chamber A fed by a proportional pressure valve (first order), internal leakage
//! A → B, damping in the pressure cylinders (throttled ports), seal friction. Its damping is
//! fixed by that hardware: the electronic damping constant does not act.

use super::cylinder::{Cylinder, Medium};
use crate::config::DriveConfig;

pub fn cylinder(d: &DriveConfig) -> Cylinder {
    let mut c = Cylinder::new(
        d,
        Medium::Oil {
            bulk_modulus: d.bulk_modulus,
        },
        d.valve_conductance,
        d.valve_time_constant,
    );
    c.damping = d.cylinder_damping;
    c
}
