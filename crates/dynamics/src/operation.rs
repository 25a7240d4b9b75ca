//! Operating the drive in a simulation: the `[operation]` table (the state machine's
//! parameters, totals over the drives like the set points) and the scripted `[[command]]`
//! entries (docs/scenario-format.md, docs/controller.md).

use contactroll_control::{DriveCommand, StateMachineParams};
use serde::Deserialize;

use crate::config::{Config, JSON_INFINITY};

fn inf() -> f64 {
    f64::INFINITY
}
fn neg_inf() -> f64 {
    f64::NEG_INFINITY
}
// The defaults of the parameter table (python/contactroll/parameters.py, `operation.*`),
// as DriveConfig's mirror `drive.*`: a scenario without `[operation]` omits the table.
fn d_park() -> f64 {
    0.05
}
fn d_approach() -> f64 {
    -0.01
}
fn d_roll_change() -> f64 {
    0.03
}
fn d_contact_force() -> f64 {
    1000.0
}
fn d_approach_speed() -> f64 {
    0.01
}
fn d_max_speed() -> f64 {
    0.1
}
fn d_max_acceleration() -> f64 {
    0.5
}
fn d_max_jerk() -> f64 {
    5.0
}
fn d_position_gain() -> f64 {
    1e6
}
fn d_velocity_gain() -> f64 {
    5e4
}

/// The state the drives start in.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum InitialState {
    /// Pressing from the start, the rolls touching (the simulations before the state machine).
    #[default]
    Pressing,
    /// Enabled at the park position, holding.
    Standstill,
    /// Torque off at the park position.
    Disabled,
}

/// The `[operation]` table. Forces, force rates, gains and the moving mass are totals over
/// the drives (each drive takes its share, as of `drive.force_set`); positions, speeds and
/// times are those of the slider.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperationConfig {
    #[serde(default)]
    pub initial_state: InitialState,
    /// Fall rate of the force set point (N/s); None: `drive.force_ramp` (the rise rate).
    #[serde(default)]
    pub force_ramp_down: Option<f64>,
    #[serde(default = "inf")]
    pub damping_ramp_up: f64,
    #[serde(default = "inf")]
    pub damping_ramp_down: f64,
    #[serde(default = "d_park")]
    pub park_position: f64,
    #[serde(default = "d_approach")]
    pub approach_position: f64,
    #[serde(default = "d_roll_change")]
    pub roll_change_position: f64,
    #[serde(default)]
    pub roll_change_dwell: f64,
    #[serde(default = "neg_inf")]
    pub contact_position: f64,
    #[serde(default = "d_contact_force")]
    pub contact_force: f64,
    #[serde(default = "d_approach_speed")]
    pub approach_speed: f64,
    #[serde(default = "d_max_speed")]
    pub max_speed: f64,
    #[serde(default = "d_max_acceleration")]
    pub max_acceleration: f64,
    #[serde(default = "d_max_jerk")]
    pub max_jerk: f64,
    #[serde(default = "d_position_gain")]
    pub position_gain: f64,
    #[serde(default = "d_velocity_gain")]
    pub velocity_gain: f64,
    #[serde(default)]
    pub feedforward_mass: f64,
    #[serde(default = "inf")]
    pub following_error_limit: f64,
    #[serde(default = "inf")]
    pub encoder_jump_limit: f64,
    #[serde(default = "inf")]
    pub encoder_frozen_time: f64,
    #[serde(default = "inf")]
    pub force_limit_time: f64,
    #[serde(default = "inf")]
    pub bounce_speed: f64,
    #[serde(default = "inf")]
    pub watchdog_time: f64,
}

impl Default for OperationConfig {
    fn default() -> Self {
        // The serde defaults of an empty table.
        serde_json::from_str("{}").unwrap_or_else(|_| unreachable!("an empty table parses"))
    }
}

impl OperationConfig {
    /// JSON has no infinity: ±1e300 and beyond read as ±inf.
    pub fn normalise(&mut self) {
        let o = self;
        let mut fields = [
            &mut o.damping_ramp_up,
            &mut o.damping_ramp_down,
            &mut o.contact_position,
            &mut o.contact_force,
            &mut o.following_error_limit,
            &mut o.encoder_jump_limit,
            &mut o.encoder_frozen_time,
            &mut o.force_limit_time,
            &mut o.bounce_speed,
            &mut o.watchdog_time,
        ];
        for x in fields.iter_mut() {
            if x.abs() >= JSON_INFINITY {
                **x = f64::INFINITY.copysign(**x);
            }
        }
        if let Some(r) = o.force_ramp_down.as_mut() {
            if *r >= JSON_INFINITY {
                *r = f64::INFINITY;
            }
        }
    }
}

/// A command of a scripted `[[command]]` entry.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum CommandKind {
    Enable,
    Disable,
    Approach,
    Retract,
    RollChange,
    Acknowledge,
}

impl CommandKind {
    /// The command of its scenario-file name (`"roll_change"`), by the same names as a
    /// `[[command]]` entry: the twin's commands go through here too.
    pub fn parse(name: &str) -> Result<Self, String> {
        serde_json::from_value(serde_json::Value::String(name.into())).map_err(|_| {
            format!(
                "command: {name:?} is not one of enable, disable, approach, retract, \
                 roll_change, acknowledge"
            )
        })
    }

    pub fn command(self) -> DriveCommand {
        match self {
            CommandKind::Enable => DriveCommand::Enable,
            CommandKind::Disable => DriveCommand::Disable,
            CommandKind::Approach => DriveCommand::Approach,
            CommandKind::Retract => DriveCommand::Retract,
            CommandKind::RollChange => DriveCommand::RollChange,
            CommandKind::Acknowledge => DriveCommand::Acknowledge,
        }
    }
}

/// One `[[command]]` entry: `command` at `time` (s), acting at the first sample at or after
/// it (the schedule's rule).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandEntry {
    pub time: f64,
    pub command: CommandKind,
}

/// The state machine's parameters of one of `c.drive.count` drives.
pub fn state_machine_params(c: &Config) -> StateMachineParams {
    let o = &c.operation;
    let share = 1.0 / c.drive.count as f64;
    let force_ramp_up = c.drive.force_ramp * share;
    StateMachineParams {
        force_ramp_up,
        force_ramp_down: o.force_ramp_down.map_or(force_ramp_up, |r| r * share),
        damping_ramp_up: o.damping_ramp_up * share,
        damping_ramp_down: o.damping_ramp_down * share,
        park_position: o.park_position,
        approach_position: o.approach_position,
        roll_change_position: o.roll_change_position,
        roll_change_dwell: o.roll_change_dwell,
        contact_position: o.contact_position,
        contact_force: o.contact_force * share,
        approach_speed: o.approach_speed,
        max_speed: o.max_speed,
        max_acceleration: o.max_acceleration,
        max_jerk: o.max_jerk,
        position_gain: o.position_gain * share,
        velocity_gain: o.velocity_gain * share,
        feedforward_mass: o.feedforward_mass * share,
        following_error_limit: o.following_error_limit,
        encoder_jump_limit: o.encoder_jump_limit,
        encoder_frozen_time: o.encoder_frozen_time,
        force_limit_time: o.force_limit_time,
        bounce_speed: o.bounce_speed,
        watchdog_time: o.watchdog_time,
    }
}

#[cfg(test)]
mod tests {

    use contactroll_control::{DriveCommand, DriveState, Fault};

    use super::CommandKind;
    use crate::config::Config;
    use crate::simulation::tests::{column, config as simulation_config, run};
    use crate::Simulation;

    /// The small frozen winder of the simulation tests (3 kN, 5000 N·s/m, 20 kN/s), over
    /// 3 s and parked 10 mm off; `extra` is spliced into the top level (command, schedule).
    fn config(extra: &str) -> Config {
        let operation = r#", "operation": {"initial_state": "standstill", "park_position": 0.01,
                           "approach_position": -0.005, "roll_change_position": 0.005,
                           "approach_speed": 0.02, "max_acceleration": 0.2, "max_jerk": 2.0,
                           "position_gain": 2e6, "velocity_gain": 6e4,
                           "feedforward_mass": 1800.0, "contact_force": 1000.0,
                           "force_ramp_down": 10000.0}"#;
        let mut c = simulation_config(&format!("{operation}{extra}"), r#", "force_ramp": 20000.0"#);
        c.time.end = 13.0;
        c
    }

    /// The states of the recorded `drive_state` column in order, repeats dropped.
    fn states(sim: &Simulation) -> Vec<u8> {
        let mut seq: Vec<u8> = Vec::new();
        for &s in column(sim, "drive_state") {
            if seq.last() != Some(&(s as u8)) {
                seq.push(s as u8);
            }
        }
        seq
    }

    const fn s(state: DriveState) -> u8 {
        state as u8
    }

    #[test]
    fn scripted_commands_approach_press_retract_without_a_bounce() {
        let sim = run(&config(
            r#", "command": [{"time": 10.1, "command": "approach"},
                             {"time": 12.0, "command": "retract"}]"#,
        ));
        use DriveState::*;
        assert_eq!(
            states(&sim),
            [
                s(Standstill),
                s(Approach),
                s(Pressing),
                s(Retract),
                s(Standstill)
            ]
        );
        // Opened on purpose: no bounce event, and the extremes are those of pressing.
        assert!(sim.events.is_empty(), "{:?}", sim.events);
        assert!(sim.stats.delta_min > 0.0, "{}", sim.stats.delta_min);
        assert!(sim.stats.first_touch.is_some());
        // The command acts at its sample: approach from 10.1 s.
        let (t, st) = (column(&sim, "t"), column(&sim, "drive_state"));
        let k = t.iter().position(|&x| x >= 10.1 - 1e-9).unwrap();
        assert_eq!(
            (st[k - 1], st[k]),
            (s(Standstill) as f64, s(Approach) as f64)
        );
        // Pressing at the set point before the retract; back at park 10 mm off after it.
        let f_nip = column(&sim, "f_nip");
        let before = t.iter().position(|&x| x >= 11.9).unwrap();
        assert!((f_nip[before] - 3000.0).abs() < 150.0, "{}", f_nip[before]);
        let x_act = sim.state[crate::lumped::XS] - sim.state[crate::lumped::XP];
        assert!((x_act - 0.01).abs() < 1e-4, "{x_act}");
        assert_eq!(sim.stats.commands_refused, 0);
    }

    #[test]
    fn a_roll_change_waits_off_the_roll_then_presses_again() {
        let mut c = config(
            r#", "command": [{"time": 10.1, "command": "approach"},
                             {"time": 11.5, "command": "roll_change"}]"#,
        );
        c.operation.roll_change_dwell = 0.2;
        let sim = run(&c);
        use DriveState::*;
        assert_eq!(
            states(&sim),
            [
                s(Standstill),
                s(Approach),
                s(Pressing),
                s(RollChange),
                s(Approach),
                s(Pressing)
            ]
        );
        assert!(sim.events.is_empty(), "{:?}", sim.events);
    }

    #[test]
    fn command_is_refused_where_the_state_does_not_take_it_and_a_scripted_one_is_counted() {
        let c = config(r#", "command": [{"time": 10.1, "command": "enable"}]"#);
        let mut sim = Simulation::new(&c).unwrap();
        assert_eq!(sim.drive_state(0), DriveState::Standstill);
        let mut pressing = config("");
        pressing.operation.initial_state = super::InitialState::Pressing;
        let mut p = Simulation::new(&pressing).unwrap();
        let e = p.command(DriveCommand::Approach).unwrap_err();
        assert_eq!(e.state, DriveState::Pressing);
        assert_eq!(p.drive_state(1), DriveState::Pressing, "nothing changed");
        p.command(DriveCommand::Retract).unwrap();
        p.step_sample().unwrap();
        assert_eq!(
            (p.drive_state(0), p.drive_state(1)),
            (DriveState::Retract, DriveState::Retract)
        );
        assert_eq!(p.drive_fault(0), Fault::None);
        // Enable at standstill is accepted (nothing to do); Approach is refused in Disabled.
        sim.command(DriveCommand::Disable).unwrap();
        assert!(sim.command(DriveCommand::Approach).is_err());
        let mut c = config(r#", "command": [{"time": 10.1, "command": "retract"}]"#);
        c.operation.initial_state = super::InitialState::Disabled;
        c.time.end = 10.2;
        let sim = run(&c);
        assert_eq!(sim.stats.commands_refused, 1, "retract while disabled");
        assert!(
            column(&sim, "f_mot").iter().all(|&f| f == 0.0),
            "torque off"
        );
    }

    #[test]
    fn the_force_set_point_rises_and_falls_at_its_rates_and_the_ramps_change_at_run_time() {
        let mut c = config(
            r#", "schedule": [{"time": 10.2, "force_set": 4000.0},
                              {"time": 10.5, "force_set": 2000.0}]"#,
        );
        c.operation.initial_state = super::InitialState::Pressing;
        c.time.end = 11.5;
        let mut sim = Simulation::new(&c).unwrap();
        while sim.t < 10.7 - 1e-9 {
            sim.step_sample().unwrap();
        }
        // From 10.7 s: rise at 40 kN/s, fall at 5 kN/s (totals).
        sim.set_ramps(40000.0, 5000.0, f64::INFINITY, f64::INFINITY)
            .unwrap();
        sim.set_points.force_set = 3000.0;
        let err = sim.set_ramps(0.0, 1.0, 1.0, 1.0).unwrap_err().to_string();
        assert!(
            err.contains("drive.force_ramp") && err.contains("(0, inf]"),
            "{err}"
        );
        sim.run(|_| true).unwrap();
        let (t, f) = (column(&sim, "t"), column(&sim, "f_set"));
        let rate = |a: f64, b: f64| {
            let (i, j) = (
                t.iter().position(|&x| x >= a).unwrap(),
                t.iter().position(|&x| x >= b).unwrap(),
            );
            (f[j] - f[i]) / (t[j] - t[i])
        };
        assert!(
            (rate(10.21, 10.24) - 20000.0).abs() < 1.0,
            "rise {}",
            rate(10.21, 10.24)
        );
        assert!(
            (rate(10.51, 10.6) + 10000.0).abs() < 1.0,
            "fall {}",
            rate(10.51, 10.6)
        );
        assert!(
            (rate(10.701, 10.72) - 40000.0).abs() < 1.0,
            "new rise {}",
            rate(10.701, 10.72)
        );
    }

    #[test]
    fn an_operation_parameter_outside_its_range_is_named() {
        let mut c = config("");
        c.operation.approach_position = 0.02;
        let e = Simulation::new(&c).err().unwrap().to_string();
        assert!(
            e.contains("operation.approach_position") && e.contains("park_position"),
            "{e}"
        );
    }

    #[test]
    fn starting_in_pressing_records_pressing_and_no_fault() {
        let mut c = config("");
        c.operation.initial_state = super::InitialState::Pressing;
        c.time.end = 10.1;
        let sim = run(&c);
        assert!(column(&sim, "drive_state")
            .iter()
            .all(|&x| x == s(DriveState::Pressing) as f64));
        assert!(column(&sim, "drive_fault").iter().all(|&x| x == 0.0));
    }

    #[test]
    fn the_ramps_in_use_read_back_as_totals_and_a_refused_change_keeps_them() {
        let mut sim = Simulation::new(&config("")).unwrap();
        // drive.force_ramp 20 kN/s, operation.force_ramp_down 10 kN/s, damping steps.
        let steps = [20000.0, 10000.0, f64::INFINITY, f64::INFINITY];
        assert_eq!(sim.ramps(), steps);
        sim.set_ramps(40000.0, 5000.0, 3000.0, 1500.0).unwrap();
        assert_eq!(sim.ramps(), [40000.0, 5000.0, 3000.0, 1500.0]);
        assert!(sim.set_ramps(1.0, -1.0, 1.0, 1.0).is_err());
        assert_eq!(sim.ramps(), [40000.0, 5000.0, 3000.0, 1500.0]);
    }

    /// Samples stepped until the set-point watchdog trips (None: not within `n`).
    fn samples_to_watchdog(
        sim: &mut Simulation,
        n: u64,
        refresh_every: Option<u64>,
    ) -> Option<u64> {
        for k in 0..n {
            if refresh_every.is_some_and(|m| k % m == 0) {
                sim.set_point_refresh = Some(true);
            }
            sim.step(1).unwrap();
            if sim.drive_fault(0) == Fault::SetPointWatchdog {
                return Some(k);
            }
        }
        None
    }

    #[test]
    fn a_live_writer_gone_silent_trips_the_set_point_watchdog_one_refreshing_does_not() {
        let mut c = config("");
        c.operation.initial_state = super::InitialState::Pressing;
        c.operation.watchdog_time = 0.05;
        let ts = c.time.sample_time;
        let n = (0.3 / ts).round() as u64;
        // The scenario's set points are always fresh.
        let mut sim = Simulation::new(&c).unwrap();
        assert_eq!(samples_to_watchdog(&mut sim, n, None), None);
        // A writer refreshing every 20 ms keeps it alive.
        let mut sim = Simulation::new(&c).unwrap();
        sim.set_point_refresh = Some(false);
        let every = (0.02 / ts).round() as u64;
        assert_eq!(samples_to_watchdog(&mut sim, n, Some(every)), None);
        // Silent after one refresh: the fault after watchdog_time, holding the force.
        let mut sim = Simulation::new(&c).unwrap();
        sim.set_point_refresh = Some(true);
        let k = samples_to_watchdog(&mut sim, n, None).expect("the watchdog trips");
        assert!(
            (k as f64 * ts - 0.05).abs() <= 2.0 * ts,
            "after {} s",
            k as f64 * ts
        );
        assert_eq!(sim.drive_state(0), DriveState::Fault);
        assert_eq!(
            sim.machine(0).reaction(),
            contactroll_control::Reaction::HoldForce
        );
    }

    #[test]
    fn a_command_parses_by_its_scenario_file_name_and_an_unknown_one_is_named() {
        assert_eq!(
            CommandKind::parse("roll_change").map(CommandKind::command),
            Ok(DriveCommand::RollChange)
        );
        assert_eq!(
            CommandKind::parse("acknowledge"),
            Ok(CommandKind::Acknowledge)
        );
        let e = CommandKind::parse("Explode").unwrap_err();
        assert!(
            e.starts_with("command: \"Explode\" is not one of enable,"),
            "{e}"
        );
    }
}
