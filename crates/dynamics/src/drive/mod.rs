//! The feeding drive as its own component of the lumped plant (`drive.type`):
//!
//! - `linear_motor` (default, the paper's drive): a force source behind a first-order current
//!   loop on the slider, states `f_1, f_2` (8, 9); the electronic damping acts through it.
//! - `pneumatic`, `hydraulic`: a cylinder on the frame, chamber pressures and the pressure
//!   source as states; `spindle_spring`: a position-controlled spindle, nut and pre-stressed
//!   spring package. Each has its own moving mass (piston and lever, nut) with friction, and
//!   sets the nip force through its own physics (pressure, spring travel); its damping is the
//!   hardware's, the electronic damping constant does not act on it.
//!
//! Every conventional drive has a play (backlash, a dead zone with contact stiffness and
//! damping) whose place is a parameter: between the drive's moving mass and the slider
//! (`drive_slider`; for the spindle between spring package and slider), in the roll's bearing or lever between contact roll and slider
//! (`roll_bearing`, the flanks take C_S and b_S) or between spindle and nut (`spindle_nut`).
//! Wear grows it over operating hours: `play = backlash + wear_rate·hours`.
//!
//! States appended after the linear motor's (indices 0–9 unchanged): `x_d, v_d` of the
//! moving mass (z, from the unloaded configuration) and three drive states: chamber pressures
//! p_A, p_B and the source pressure (cylinders), or the spindle's extension (spindle).
//! `drive.count` identical drives act in parallel (the moving mass is one drive's, forces on
//! slider and frame are `count` times one drive's).
//!
//! Conventional drives are nonlinear (friction, play): the plant is stepped by RK4 with the
//! located nip events, never by the exact stepper (`Drive::exact_steppable`).

pub mod backlash;
pub mod cylinder;
pub mod friction;
pub mod hydraulic;
pub mod linear_motor;
pub mod pneumatic;
pub mod spindle_spring;

use crate::config::{check, non_negative, positive, DriveConfig};
use crate::error::CoreError;
use contactroll_control::DriveOutputs;
use cylinder::{Cylinder, AMBIENT};
use friction::Friction;
use linear_motor::LinearMotor;
use spindle_spring::SpindleSpring;

/// Indices of the drive states, after the linear motor's force states.
pub const XD: usize = 10;
pub const VD: usize = 11;
/// Chamber A pressure (Pa) or the spindle's extension (m).
pub const DA: usize = 12;
/// Chamber B pressure (Pa).
pub const DB: usize = 13;
/// The source's (regulator, valve) pressure (Pa).
pub const DS: usize = 14;
pub const N_DRIVE_STATES: usize = 5;

/// The allowed values of `drive.type` and `drive.backlash_place`.
pub const TYPES: [&str; 4] = ["linear_motor", "pneumatic", "hydraulic", "spindle_spring"];
pub const PLACES: [&str; 3] = ["drive_slider", "roll_bearing", "spindle_nut"];

pub fn d_type() -> String {
    "linear_motor".into()
}
pub fn d_place() -> String {
    "drive_slider".into()
}
pub fn d_moving_mass() -> f64 {
    15.0
}
pub fn d_contact_stiffness() -> f64 {
    1e8
}
pub fn d_contact_damping() -> f64 {
    1e3
}
pub fn d_stribeck_velocity() -> f64 {
    5e-3
}
pub fn d_bore() -> f64 {
    0.1
}
pub fn d_rod() -> f64 {
    0.025
}
pub fn d_stroke() -> f64 {
    0.1
}
pub fn d_stroke_position() -> f64 {
    0.05
}
pub fn d_dead_volume() -> f64 {
    5e-5
}
pub fn d_back_pressure() -> f64 {
    AMBIENT
}
pub fn d_polytropic_index() -> f64 {
    1.3
}
pub fn d_regulator_time_constant() -> f64 {
    0.05
}
pub fn d_regulator_conductance() -> f64 {
    5e-8
}
pub fn d_bulk_modulus() -> f64 {
    1.2e9
}
pub fn d_valve_time_constant() -> f64 {
    0.01
}
pub fn d_valve_conductance() -> f64 {
    1e-10
}
pub fn d_spring_rate() -> f64 {
    2e5
}
pub fn d_spring_prestress() -> f64 {
    1000.0
}
pub fn d_spindle_time_constant() -> f64 {
    0.02
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Place {
    DriveSlider,
    RollBearing,
    SpindleNut,
}

#[derive(Clone, Copy, Debug)]
pub enum Actuator {
    Pneumatic(Cylinder),
    Hydraulic(Cylinder),
    SpindleSpring(SpindleSpring),
}

/// Forces of one conventional drive at a state (N; `link` pushes the slider toward the mill
/// roll, `push` the actuator's force on the moving mass toward the mill roll, `damper` the
/// hardware damper's force on the moving mass along +z) and the rates of its own states.
#[derive(Clone, Copy, Debug)]
pub struct DriveForces {
    pub link: f64,
    pub push: f64,
    pub damper: f64,
    pub rates: [f64; 3],
}

#[derive(Clone, Debug)]
pub struct Conventional {
    pub actuator: Actuator,
    pub count: f64,
    pub mass: f64,
    pub inverse_mass: f64,
    pub friction: Friction,
    pub place: Place,
    /// Contact stiffness (N/m) and damping (N·s/m) of the drive's links.
    pub contact_stiffness: f64,
    pub contact_damping: f64,
    /// Play (m) at t0 and its growth (m/s of simulated time, the wear).
    play0: f64,
    wear_per_second: f64,
    t0: f64,
    /// Play (m) at this sample.
    pub play: f64,
    /// A cylinder's source pressure command (Pa) for the held force command.
    pub source_command: f64,
    /// The spindle's commanded extension at the sample instant (m) and its rate (m/s).
    pub spindle_target: f64,
    pub spindle_target_rate: f64,
}

#[derive(Clone, Debug)]
pub struct Drive {
    pub motor: LinearMotor,
    /// The conventional drive; None for the linear motor.
    pub conventional: Option<Conventional>,
}

impl Drive {
    pub fn new(d: &DriveConfig, t0: f64) -> Self {
        let friction = Friction {
            coulomb: d.coulomb_friction,
            breakaway: d.breakaway_friction.max(d.coulomb_friction),
            stribeck_velocity: d.stribeck_velocity,
            viscous: d.viscous_friction,
            inverse_stribeck_velocity: 1.0 / d.stribeck_velocity,
        };
        let actuator = match d.kind.as_str() {
            "pneumatic" => Some(Actuator::Pneumatic(pneumatic::cylinder(d))),
            "hydraulic" => Some(Actuator::Hydraulic(hydraulic::cylinder(d))),
            "spindle_spring" => Some(Actuator::SpindleSpring(SpindleSpring::new(d))),
            _ => None,
        };
        let place = match d.backlash_place.as_str() {
            "roll_bearing" => Place::RollBearing,
            "spindle_nut" => Place::SpindleNut,
            _ => Place::DriveSlider,
        };
        let play0 = d.backlash + d.wear_rate * d.operating_hours;
        Drive {
            motor: LinearMotor::new(d),
            conventional: actuator.map(|actuator| Conventional {
                actuator,
                count: d.count as f64,
                mass: d.moving_mass,
                inverse_mass: 1.0 / d.moving_mass,
                friction,
                place,
                contact_stiffness: d.contact_stiffness,
                contact_damping: d.contact_damping,
                play0,
                wear_per_second: d.wear_rate / 3600.0,
                t0,
                play: play0,
                source_command: 0.0,
                spindle_target: 0.0,
                spindle_target_rate: 0.0,
            }),
        }
    }

    /// Only the linear motor is linear between samples: the exact in-contact stepper may take
    /// it; every conventional drive (friction, play) goes to RK4 with located events.
    pub fn exact_steppable(&self) -> bool {
        self.conventional.is_none()
    }

    /// The per-drive command the plant holds over the sample: the controller's force command
    /// (set point and electronic damping) for the linear motor; the ramped set point alone
    /// for a conventional drive (its damping is its hardware's).
    #[inline]
    pub fn command(&self, out: &DriveOutputs) -> f64 {
        if self.conventional.is_none() {
            out.force_command
        } else {
            out.force_set_ramped
        }
    }
}

impl Conventional {
    /// The play (m) at `place`: this drive's play if it sits there, else none.
    #[inline]
    pub fn play_at(&self, place: Place) -> f64 {
        if self.place == place {
            self.play
        } else {
            0.0
        }
    }

    /// Wear: the play at time t (refreshed once per sample).
    pub fn on_sample(&mut self, t: f64) {
        self.play = self.play0 + self.wear_per_second * (t - self.t0);
    }

    /// Compression (m) of the play's link (0 where its pressing flank closes).
    #[inline]
    fn play_compression(&self, y: &[f64]) -> f64 {
        match self.place {
            Place::DriveSlider => y[crate::lumped::XS] - y[XD] - self.link_offset(),
            Place::RollBearing => y[crate::lumped::XCW] - y[crate::lumped::XS],
            Place::SpindleNut => y[XD] - y[crate::lumped::XP] + y[DA],
        }
    }

    /// Whether the play is open at state y.
    pub fn play_open(&self, y: &[f64]) -> bool {
        backlash::is_open(self.play_compression(y), self.play)
    }

    /// The stepper's switch (`System::switch`): its sign changes where the moving mass
    /// enters or leaves the friction's stick band (|w| − STICK_VELOCITY, Karnopp) and where
    /// the play closes or opens (the sign flipped while it is open), so RK4 steps are split
    /// there; two switches inside one step cancel and that step is taken whole. While the play
    /// stays closed the switch is the stick band's alone, bit for bit as without a play: a
    /// play that never opens changes nothing.
    #[inline]
    pub fn switch(&self, y: &[f64]) -> f64 {
        let stick = if self.friction.is_none() {
            1.0
        } else {
            (y[VD] - y[crate::lumped::VP]).abs() - friction::STICK_VELOCITY
        };
        if self.play > 0.0 && backlash::is_open(self.play_compression(y), self.play) {
            -stick
        } else {
            stick
        }
    }

    /// Compression (m) of the link to the slider at which its pressing flank closes: 0 for a
    /// cylinder's rod, the package's cage for a spindle (where the package's force is 0).
    #[inline]
    fn link_offset(&self) -> f64 {
        match &self.actuator {
            Actuator::SpindleSpring(s) => s.compression_for(0.0),
            _ => 0.0,
        }
    }

    /// Chamber pressures (Pa) of a cylinder drive, (0, 0) otherwise.
    pub fn pressures(&self, y: &[f64]) -> (f64, f64) {
        match self.actuator {
            Actuator::Pneumatic(_) | Actuator::Hydraulic(_) => (y[DA], y[DB]),
            Actuator::SpindleSpring(_) => (0.0, 0.0),
        }
    }

    /// One drive's forces and state rates at the held command (`source_command`,
    /// `spindle_target`, see `Lumped::hold_command`); `t_in_sample` the time since the sample
    /// instant (the spindle's target moves with the roll).
    #[inline]
    pub fn forces(&self, y: &[f64], t_in_sample: f64) -> DriveForces {
        use crate::lumped::{VP, VS, XP, XS};
        let k = self.contact_stiffness;
        let b = self.contact_damping;
        match &self.actuator {
            Actuator::Pneumatic(c) | Actuator::Hydraulic(c) => {
                let (e, e_rate) = (y[XP] - y[XD], y[VP] - y[VD]);
                let (q, q_rate) = (y[XS] - y[XD], y[VS] - y[VD]);
                let play = self.play_at(Place::DriveSlider);
                let r = c.rates(e, e_rate, [y[DA], y[DB], y[DS]], self.source_command);
                DriveForces {
                    link: backlash::force(q, q_rate, play, k, b),
                    push: c.piston_force(y[DA], y[DB]),
                    damper: c.damping * e_rate,
                    rates: [r.a, r.b, r.source],
                }
            }
            Actuator::SpindleSpring(s) => {
                let target = self.spindle_target + self.spindle_target_rate * t_in_sample;
                let extension_rate = (target - y[DA]) * s.rate;
                let q_thread = y[XD] - y[XP] + y[DA];
                let rate_thread = y[VD] - y[VP] + extension_rate;
                let play = self.play_at(Place::SpindleNut);
                // The package presses down to its cage; below, the link to the slider is a
                // play (if it sits there) and a pulling flank.
                let q = y[XS] - y[XD];
                let cage = self.link_offset();
                let link = if q >= cage {
                    s.package_force(q)
                } else {
                    let play_link = self.play_at(Place::DriveSlider);
                    backlash::force(q - cage, y[VS] - y[VD], play_link, k, b)
                };
                DriveForces {
                    link,
                    push: backlash::force(q_thread, rate_thread, play, k, b),
                    damper: 0.0,
                    rates: [extension_rate, 0.0, 0.0],
                }
            }
        }
    }

    /// The drive states in static equilibrium pressing with `force` (N per drive), the slider
    /// at `x_s` and the frame at `x_p` (m), all moving at `retreat` (m/s, the frame standing).
    pub fn equilibrium(&self, force: f64, x_s: f64, x_p: f64, retreat: f64, y: &mut [f64]) {
        y[VD] = retreat;
        match &self.actuator {
            Actuator::Pneumatic(c) | Actuator::Hydraulic(c) => {
                y[XD] = x_s - force / self.contact_stiffness;
                let p = c.pressure_for(force);
                y[DA] = p;
                y[DB] = c.back_pressure;
                y[DS] = p;
            }
            Actuator::SpindleSpring(s) => {
                y[XD] = x_s - s.compression_for(force);
                y[DA] = force / self.contact_stiffness - y[XD] + x_p;
            }
        }
    }

    /// The drive states at rest without force, the slider at `x_s`, the frame at 0: the play
    /// in the middle of its dead zone (a press-on crosses half of it).
    pub fn at_rest(&self, x_s: f64, y: &mut [f64]) {
        match &self.actuator {
            Actuator::Pneumatic(c) | Actuator::Hydraulic(c) => {
                y[XD] = x_s + 0.5 * self.play_at(Place::DriveSlider);
                y[DA] = c.back_pressure;
                y[DB] = c.back_pressure;
                y[DS] = c.back_pressure;
            }
            Actuator::SpindleSpring(s) => {
                y[XD] = x_s - s.compression_for(0.0) + 0.5 * self.play_at(Place::DriveSlider);
                y[DA] = -0.5 * self.play_at(Place::SpindleNut) - y[XD];
            }
        }
    }

    /// The spindle's extension (m) that presses with `force` (N per drive) given the slider
    /// and frame positions of the plant's equilibrium under it.
    pub fn spindle_extension(&self, force: f64, x_s: f64, x_p: f64) -> f64 {
        match &self.actuator {
            Actuator::SpindleSpring(s) => {
                let x_d = x_s - s.compression_for(force);
                force / self.contact_stiffness - x_d + x_p
            }
            _ => 0.0,
        }
    }

    /// A bound on the drive's own eigenvalues (rad/s) and on its link's on the slider of mass
    /// `slider_mass`, for the RK4 stability check; `force_max` the largest force set point
    /// per drive.
    pub fn eigenvalue_bound(&self, slider_mass: f64, force_max: f64) -> f64 {
        let k_link = self.contact_stiffness;
        let (k_own, b_own, rate) = match &self.actuator {
            Actuator::Pneumatic(c) | Actuator::Hydraulic(c) => {
                // Pressures up to twice the highest commanded one (overshoot while moving).
                let p = 2.0 * c.pressure_for(force_max).max(c.back_pressure);
                (c.stiffness(0.0, p, p), c.damping, c.rate_bound(p))
            }
            Actuator::SpindleSpring(s) => (
                s.spring_rate.max(s.cage_stiffness),
                0.0,
                1.0 / s.time_constant,
            ),
        };
        let m = self.mass;
        let w = (2.0 * (2.0 * k_link + k_own) / m)
            .max(2.0 * self.count * k_link / slider_mass)
            .sqrt();
        let d = 2.0 * (2.0 * self.contact_damping + b_own + self.friction.viscous) / m;
        (w + d).max(rate).max(1.0 / friction::STICK_TIME)
    }
}

/// The core's checks of the drive kind's fields (Python checks first and names the fields
/// given for another kind).
pub fn validate(d: &DriveConfig) -> Result<(), CoreError> {
    if !TYPES.contains(&d.kind.as_str()) {
        return Err(CoreError::Config(format!(
            "drive.type: '{}' is not one of {:?}",
            d.kind, TYPES
        )));
    }
    if !PLACES.contains(&d.backlash_place.as_str()) {
        return Err(CoreError::Config(format!(
            "drive.backlash_place: '{}' is not one of {:?}",
            d.backlash_place, PLACES
        )));
    }
    if d.kind == "linear_motor" {
        return Ok(());
    }
    let allowed: &[&str] = if d.kind == "spindle_spring" {
        &PLACES
    } else {
        &["drive_slider", "roll_bearing"]
    };
    if !allowed.contains(&d.backlash_place.as_str()) {
        return Err(CoreError::Config(format!(
            "drive.backlash_place: '{}' is not one of {:?} for a {} drive",
            d.backlash_place, allowed, d.kind
        )));
    }
    positive("drive.moving_mass", d.moving_mass)?;
    non_negative("drive.backlash", d.backlash)?;
    non_negative("drive.wear_rate", d.wear_rate)?;
    non_negative("drive.operating_hours", d.operating_hours)?;
    positive("drive.contact_stiffness", d.contact_stiffness)?;
    non_negative("drive.contact_damping", d.contact_damping)?;
    non_negative("drive.coulomb_friction", d.coulomb_friction)?;
    non_negative("drive.breakaway_friction", d.breakaway_friction)?;
    positive("drive.stribeck_velocity", d.stribeck_velocity)?;
    non_negative("drive.viscous_friction", d.viscous_friction)?;
    match d.kind.as_str() {
        "spindle_spring" => {
            positive("drive.spring_rate", d.spring_rate)?;
            non_negative("drive.spring_prestress", d.spring_prestress)?;
            positive("drive.spindle_time_constant", d.spindle_time_constant)?;
        }
        kind => {
            positive("drive.bore", d.bore)?;
            check(
                d.rod >= 0.0 && d.rod < d.bore,
                "drive.rod",
                d.rod,
                "[0, drive.bore) m",
            )?;
            positive("drive.stroke", d.stroke)?;
            check(
                d.stroke_position >= 0.0 && d.stroke_position <= d.stroke,
                "drive.stroke_position",
                d.stroke_position,
                "[0, drive.stroke] m",
            )?;
            positive("drive.dead_volume_a", d.dead_volume_a)?;
            positive("drive.dead_volume_b", d.dead_volume_b)?;
            positive("drive.back_pressure", d.back_pressure)?;
            if kind == "pneumatic" {
                check(
                    (1.0..=1.4).contains(&d.polytropic_index),
                    "drive.polytropic_index",
                    d.polytropic_index,
                    "[1, 1.4]",
                )?;
                positive("drive.regulator_time_constant", d.regulator_time_constant)?;
                non_negative("drive.regulator_conductance", d.regulator_conductance)?;
                non_negative("drive.damper_damping", d.damper_damping)?;
            } else {
                positive("drive.bulk_modulus", d.bulk_modulus)?;
                positive("drive.valve_time_constant", d.valve_time_constant)?;
                non_negative("drive.valve_conductance", d.valve_conductance)?;
                non_negative("drive.leakage", d.leakage)?;
                non_negative("drive.cylinder_damping", d.cylinder_damping)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive_config(json: &str) -> DriveConfig {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn wear_grows_the_play_over_operating_hours_and_over_the_run() {
        let d = drive_config(
            r#"{"type": "pneumatic", "backlash": 1e-4, "wear_rate": 1e-6,
                "operating_hours": 100.0}"#,
        );
        let mut drive = Drive::new(&d, 3500.0);
        let c = drive.conventional.as_mut().unwrap();
        assert!((c.play - 2e-4).abs() < 1e-15, "{}", c.play);
        c.on_sample(3500.0 + 3600.0);
        assert!((c.play - 2.01e-4).abs() < 1e-15, "{}", c.play);
    }

    #[test]
    fn the_switch_changes_sign_where_the_play_closes_and_where_the_mass_sticks() {
        use crate::lumped::{N_STATE, XS};
        let d =
            drive_config(r#"{"type": "pneumatic", "backlash": 1e-4, "coulomb_friction": 50.0}"#);
        let drive = Drive::new(&d, 0.0);
        let c = drive.conventional.as_ref().unwrap();
        let state = |q: f64, w: f64| {
            let mut y = [0.0; N_STATE];
            y[XS] = q; // compression of the drive–slider link: x_s − x_d
            y[VD] = w;
            y
        };
        let sliding = 10.0 * friction::STICK_VELOCITY;
        assert!(
            c.switch(&state(1e-5, sliding)) > 0.0,
            "pressing flank closed, sliding"
        );
        assert!(c.switch(&state(-5e-5, sliding)) < 0.0, "inside the play");
        assert!(
            c.switch(&state(-2e-4, sliding)) > 0.0,
            "pulling flank closed"
        );
        assert!(c.switch(&state(1e-5, 0.0)) < 0.0, "stuck");
        assert!(
            c.switch(&state(-5e-5, 0.0)) > 0.0,
            "open and stuck: both switched"
        );
    }

    #[test]
    fn the_linear_motor_has_no_conventional_part_and_takes_the_force_command() {
        let drive = Drive::new(&drive_config("{}"), 0.0);
        assert!(drive.exact_steppable());
        let out = DriveOutputs {
            force_command: 1200.0,
            force_set_ramped: 1500.0,
            ..DriveOutputs::default()
        };
        assert_eq!(drive.command(&out), 1200.0);
        let pneumatic = Drive::new(&drive_config(r#"{"type": "pneumatic"}"#), 0.0);
        assert!(!pneumatic.exact_steppable());
        // The set point alone: the electronic damping does not act on a conventional drive.
        assert_eq!(pneumatic.command(&out), 1500.0);
    }
}
