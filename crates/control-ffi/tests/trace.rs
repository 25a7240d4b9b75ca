//! Writes the controller's reference trace for the C test (`tests/c/test_controller.c`):
//! the parameters, then per sample the inputs and the outputs of the Rust controller, every
//! double as the hex of its bits. The C program replays the inputs through the C ABI and
//! requires the same bits: a step response of the force set point with the damping acting,
//! the peak force limit, a velocity trip and its acknowledge. A second trace
//! (`target/state_machine_trace.txt`, replayed by `tests/c/test_state_machine.c`) drives the
//! drive's state machine against a simulated slider: enable, approach until contact (the
//! bumpless switch into pressing), the set-point watchdog (hold force) and its acknowledge,
//! the force-at-limit fault (retract) and its acknowledge, back at park; with the commands
//! and their answers, refused ones included.

use std::fmt::Write as _;
use std::path::PathBuf;

use contactroll_control::{DriveController, DriveInputs, DriveOutputs, DriveParams};

const T: f64 = 125e-6;

fn hex(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

/// Encoder position (m) of the scripted run at sample `k`: at rest, a damped 12 Hz swing
/// after the set-point step (k = 100), a fast 0.8 m/s retreat from k = 2000 (the damping
/// force exceeds the peak force), a 2 m/s jump at k = 2600 (past the velocity limit: a trip).
fn position(k: u32) -> f64 {
    let t = f64::from(k) * T;
    let swing = if k >= 100 {
        let s = t - 100.0 * T;
        2e-4 * (1.0 - (-s / 0.05).exp() * (2.0 * std::f64::consts::PI * 12.0 * s).cos())
    } else {
        0.0
    };
    let retreat = if k >= 2000 {
        0.8 * (t - 2000.0 * T).min(0.01)
    } else {
        0.0
    };
    let jump = if (2600..2620).contains(&k) {
        2.0 * (t - 2600.0 * T)
    } else {
        0.0
    };
    swing + retreat + jump
}

fn params() -> DriveParams {
    DriveParams {
        encoder_resolution: 1e-6,
        speed_filter_time_constant: 5e-4,
        suppression_time_constant: 2.0,
        integral_time: 0.05,
        force_ramp: 1e5,
        peak_force: 5000.0,
        continuous_force: 3000.0,
        thermal_time_constant: 0.2,
        standstill_derating: 0.7,
        standstill_speed: 1e-3,
        velocity_limit: 1.0,
        computation_delay: 1,
        ..DriveParams::ideal(T)
    }
}

/// The `params` line: the drive's parameters in the order of `CrDriveParamValues`.
fn params_line(p: &DriveParams) -> String {
    let doubles = [
        p.sample_time,
        p.encoder_resolution,
        p.speed_filter_time_constant,
        p.suppression_time_constant,
        p.integral_time,
        p.force_ramp,
        p.peak_force,
        p.continuous_force,
        p.thermal_time_constant,
        p.standstill_derating,
        p.standstill_speed,
        p.velocity_limit,
    ];
    let fields: Vec<String> = doubles.iter().map(|&x| hex(x)).collect();
    format!("params {} {}", fields.join(" "), p.computation_delay)
}

fn outputs_line(o: &DriveOutputs) -> String {
    let doubles = [
        o.force_command,
        o.speed_act,
        o.diff_speed,
        o.damping_force,
        o.force_set_ramped,
    ];
    let flags = [o.limited, o.in_force, o.error, o.error_code];
    let mut s: Vec<String> = doubles.iter().map(|&x| hex(x)).collect();
    s.extend(flags.iter().map(|f| f.to_string()));
    s.join(" ")
}

#[test]
fn reference_trace_for_the_c_test_covers_response_limit_and_trip() {
    let p = params();
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 0.0);
    let mut text = String::new();
    writeln!(text, "{}", params_line(&p)).unwrap();
    let (mut limited, mut tripped) = (false, false);
    for k in 0..3200u32 {
        if k == 3000 {
            c.acknowledge();
            writeln!(text, "acknowledge").unwrap();
        }
        let input = DriveInputs {
            position: position(k),
            force_set: if k >= 100 { 1500.0 } else { 0.0 },
            damping_constant: 6000.0,
            damping_enabled: 1,
        };
        let out = c.step(&input);
        limited |= out.limited != 0;
        tripped |= out.error != 0;
        writeln!(
            text,
            "step {} {} {} {} {}",
            hex(input.position),
            hex(input.force_set),
            hex(input.damping_constant),
            input.damping_enabled,
            outputs_line(&out)
        )
        .unwrap();
    }
    assert!(
        limited && tripped,
        "the trace covers the limit ({limited}) and a trip ({tripped})"
    );
    assert_eq!(c.error_reason() as u8, 0, "acknowledged at the end");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/controller_trace.txt");
    let tmp = path.with_extension("txt.tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, &path).unwrap();
}

// -- the drive's state machine ------------------------------------------------------------

use contactroll_control::{
    DriveCommand, DriveState, DriveStateMachine, Fault, Reaction, StateMachineInputs,
    StateMachineOutputs, StateMachineParams,
};

/// The state machine's parameters of the trace: parked 3 mm off the mill roll, a 20 mm/s
/// approach, contact from 300 N, the set point ramped at 20 kN/s, the set-point watchdog at
/// 5 ms and the force-at-limit fault at 2 ms.
fn machine_params() -> StateMachineParams {
    StateMachineParams {
        force_ramp_up: 2e4,
        force_ramp_down: 2e4,
        park_position: 0.003,
        approach_position: -0.005,
        roll_change_position: 0.002,
        approach_speed: 0.02,
        contact_force: 300.0,
        position_gain: 2e5,
        velocity_gain: 4e3,
        watchdog_time: 0.005,
        force_limit_time: 0.002,
        ..StateMachineParams::defaults()
    }
}

/// A slider of 40 kg against the nip (2 MN/m, 2 kN·s/m once touching at x = 0), pushed by
/// the force command (positive toward the mill roll, −z), semi-implicit Euler at the sample
/// time; the encoder quantises to 1 µm. Only the trace's inputs come from it: the C test
/// replays them, it needs no plant.
struct Slider {
    x: f64,
    v: f64,
}

impl Slider {
    fn step(&mut self, force_command: f64) {
        let nip = if self.x < 0.0 {
            -2e6 * self.x - 2e3 * self.v
        } else {
            0.0
        };
        self.v += (nip - force_command) / 40.0 * T;
        self.x += self.v * T;
    }

    fn encoder(&self) -> f64 {
        (self.x / 1e-6).round() * 1e-6
    }
}

fn machine_outputs_line(o: &StateMachineOutputs) -> String {
    let doubles = [
        o.damping_constant_ramped,
        o.position_ref,
        o.speed_ref,
        o.following_error,
    ];
    let mut s = vec![outputs_line(&o.drive)];
    s.extend(doubles.iter().map(|&x| hex(x)));
    s.extend([o.state, o.fault, o.reaction].iter().map(|f| f.to_string()));
    s.join(" ")
}

/// The command of the script at sample `k`, with the state machine's answer: refused ones
/// included (the C test requires the same answer from `cr_state_machine_command`).
fn command_line(m: &mut DriveStateMachine, command: DriveCommand) -> (String, bool) {
    let accepted = m.command(command).is_ok();
    let code = if accepted { 0 } else { -4 };
    (format!("command {} {code}", command as u8), accepted)
}

#[test]
fn state_machine_trace_for_the_c_test_covers_approach_faults_acknowledge_and_retract() {
    let d = DriveParams {
        force_ramp: f64::INFINITY,
        ..params()
    };
    let p = machine_params();
    let mut m = DriveStateMachine::new(d, p).unwrap();
    let mut text = String::new();
    writeln!(text, "{}", params_line(&d)).unwrap();
    let machine: Vec<String> = [
        p.force_ramp_up,
        p.force_ramp_down,
        p.damping_ramp_up,
        p.damping_ramp_down,
        p.park_position,
        p.approach_position,
        p.roll_change_position,
        p.roll_change_dwell,
        p.contact_position,
        p.contact_force,
        p.approach_speed,
        p.max_speed,
        p.max_acceleration,
        p.max_jerk,
        p.position_gain,
        p.velocity_gain,
        p.feedforward_mass,
        p.following_error_limit,
        p.encoder_jump_limit,
        p.encoder_frozen_time,
        p.force_limit_time,
        p.bounce_speed,
        p.watchdog_time,
    ]
    .iter()
    .map(|&x| hex(x))
    .collect();
    writeln!(text, "machine {}", machine.join(" ")).unwrap();

    let mut slider = Slider { x: 0.003, v: 0.0 };
    let (mut force_set, mut alive, mut refused) = (1500.0, 1u8, 0);
    let mut seen: Vec<(u8, u8, u8)> = Vec::new();
    // Samples at which the script's events happened.
    let (mut pressing_at, mut watchdog_at, mut limit_at) = (None, None, None);
    let (mut switch_jump, mut last_force) = (f64::NAN, 0.0);
    let script = |m: &mut DriveStateMachine, text: &mut String, cmd: DriveCommand| {
        let (line, accepted) = command_line(m, cmd);
        writeln!(text, "{line}").unwrap();
        accepted as u32
    };
    let at = |event: Option<u32>, k: u32, after: u32| event.is_some_and(|e| k == e + after);
    // Refused while disabled (the state machine starts there), then enabled.
    refused += 1 - script(&mut m, &mut text, DriveCommand::Approach);
    script(&mut m, &mut text, DriveCommand::Enable);
    for k in 0..9000u32 {
        if k == 100 {
            script(&mut m, &mut text, DriveCommand::Approach);
        }
        if at(pressing_at, k, 400) {
            // 50 ms after contact the line's writer stops: the watchdog trips (hold force).
            alive = 0;
        }
        if at(watchdog_at, k, 20) {
            // Blocked until acknowledged, then acknowledged: pressing again.
            refused += 1 - script(&mut m, &mut text, DriveCommand::Retract);
            script(&mut m, &mut text, DriveCommand::Acknowledge);
        }
        if at(watchdog_at, k, 200) {
            // Above the peak force: at the limit for 2 ms, the drive retracts.
            force_set = 6000.0;
        }
        if at(limit_at, k, 80) {
            // Acknowledged 10 ms into the retract: on to park, then standstill.
            script(&mut m, &mut text, DriveCommand::Acknowledge);
        }
        let input = StateMachineInputs {
            drive: DriveInputs {
                position: slider.encoder(),
                force_set,
                damping_constant: 6000.0,
                damping_enabled: 1,
            },
            set_point_alive: alive,
        };
        let before = m.state();
        let out = m.step(&input);
        if before == DriveState::Approach && out.state == DriveState::Pressing as u8 {
            switch_jump = out.drive.force_command - last_force;
            pressing_at = Some(k);
        }
        if watchdog_at.is_none() && out.fault == Fault::SetPointWatchdog as u8 {
            watchdog_at = Some(k);
            alive = 1;
        }
        if limit_at.is_none() && out.fault == Fault::ForceAtLimit as u8 {
            limit_at = Some(k);
            force_set = 1500.0;
        }
        last_force = out.drive.force_command;
        slider.step(out.drive.force_command);
        let key = (out.state, out.fault, out.reaction);
        if seen.last() != Some(&key) {
            seen.push(key);
        }
        writeln!(
            text,
            "step {} {} {} {} {} {}",
            hex(input.drive.position),
            hex(input.drive.force_set),
            hex(input.drive.damping_constant),
            input.drive.damping_enabled,
            input.set_point_alive,
            machine_outputs_line(&out)
        )
        .unwrap();
    }
    eprintln!("states (state, fault, reaction): {seen:?}; force step at contact {switch_jump} N");
    use DriveState as S;
    let states: Vec<u8> = seen.iter().map(|s| s.0).collect();
    for s in [
        S::Standstill,
        S::Approach,
        S::Pressing,
        S::Fault,
        S::Retract,
    ] {
        assert!(states.contains(&(s as u8)), "{s:?} not in {seen:?}");
    }
    let fault = |f: Fault, r: Reaction| seen.contains(&(S::Fault as u8, f as u8, r as u8));
    assert!(
        fault(Fault::SetPointWatchdog, Reaction::HoldForce),
        "{seen:?}"
    );
    assert!(fault(Fault::ForceAtLimit, Reaction::Retract), "{seen:?}");
    assert_eq!(m.state(), S::Standstill, "back at park after the retract");
    assert!(refused == 2, "refused commands: {refused}");
    // Bumpless: the force command moves at contact by less than the position loop's 1 µm.
    assert!(
        switch_jump.abs() < 10.0,
        "force step at contact {switch_jump} N"
    );
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/state_machine_trace.txt");
    let tmp = path.with_extension("txt.tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, &path).unwrap();
}
