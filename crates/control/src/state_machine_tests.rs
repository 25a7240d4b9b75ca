//! The drive's state machine: every transition and fault reaction, the bumpless switches,
//! the rate-limited set points; against a toy plant where the motion matters.
extern crate std;
use crate::*;
use std::vec::Vec;

const T: f64 = 125e-6;

/// A moving mass (slider + contact roll) pushed by the drive toward −z against the nip, a
/// unilateral spring-damper touching at x = 0 (the mill roll standing still).
struct Toy {
    x: f64,
    v: f64,
    mass: f64,
    stiffness: f64,
    damping: f64,
}

impl Toy {
    fn at(x: f64) -> Self {
        Toy {
            x,
            v: 0.0,
            mass: 1000.0,
            stiffness: 5e6,
            damping: 2e4,
        }
    }
    fn nip_force(&self) -> f64 {
        if self.x < 0.0 {
            (-self.stiffness * self.x - self.damping * self.v).max(0.0)
        } else {
            0.0
        }
    }
    /// One sample with the drive's force held (semi-implicit Euler, 10 substeps).
    fn step(&mut self, force: f64) {
        let h = T / 10.0;
        for _ in 0..10 {
            let a = (-force + self.nip_force()) / self.mass;
            self.v += a * h;
            self.x += self.v * h;
        }
    }
}

fn machine_params() -> StateMachineParams {
    StateMachineParams {
        park_position: 0.02,
        approach_position: -0.005,
        roll_change_position: 0.01,
        contact_force: 800.0,
        approach_speed: 0.02,
        max_speed: 0.1,
        max_acceleration: 0.5,
        max_jerk: 10.0,
        position_gain: 2e6,
        velocity_gain: 8e4,
        feedforward_mass: 1000.0,
        ..StateMachineParams::defaults()
    }
}

fn drive_params() -> DriveParams {
    DriveParams {
        speed_filter_time_constant: 0.5e-3,
        ..DriveParams::ideal(T)
    }
}

fn machine(p: StateMachineParams) -> DriveStateMachine {
    DriveStateMachine::new(drive_params(), p).unwrap()
}

fn inputs(position: f64, force_set: f64, b: f64) -> StateMachineInputs {
    StateMachineInputs {
        drive: DriveInputs {
            position,
            force_set,
            damping_constant: b,
            damping_enabled: 1,
        },
        set_point_alive: 1,
    }
}

/// Machine and toy stepped together; returns the outputs of every sample.
fn run(
    m: &mut DriveStateMachine,
    toy: &mut Toy,
    samples: usize,
    force_set: f64,
    mut each: impl FnMut(usize, &mut DriveStateMachine),
) -> Vec<StateMachineOutputs> {
    let mut outs = Vec::with_capacity(samples);
    for k in 0..samples {
        each(k, m);
        let out = m.step(&inputs(toy.x, force_set, 2e4));
        toy.step(out.drive.force_command);
        outs.push(out);
    }
    outs
}

fn state_sequence(outs: &[StateMachineOutputs]) -> Vec<u8> {
    let mut seq: Vec<u8> = Vec::new();
    for o in outs {
        if seq.last() != Some(&o.state) {
            seq.push(o.state);
        }
    }
    seq
}

const S: fn(DriveState) -> u8 = |s| s as u8;

#[test]
fn rate_limited_rises_and_falls_at_their_own_rates() {
    assert_eq!(rate_limited(0.0, 10.0, 2.0, 5.0), 2.0);
    assert_eq!(rate_limited(10.0, 0.0, 2.0, 5.0), 5.0);
    assert_eq!(rate_limited(9.0, 10.0, 2.0, 5.0), 10.0);
    assert_eq!(rate_limited(3.0, -1.0, 2.0, f64::INFINITY), -1.0);
}

#[test]
fn profile_keeps_speed_acceleration_and_jerk_limits_and_stops_on_the_target() {
    let limits = ProfileLimits {
        speed: 0.1,
        acceleration: 0.5,
        jerk: 10.0,
    };
    let mut p = Profile::at(0.05);
    let (mut a_prev, mut v_peak, mut undershoot) = (0.0f64, 0.0f64, 0.0f64);
    let mut k = 0;
    while !p.arrived(-0.01) {
        p.step(-0.01, &limits, T);
        assert!(
            (p.acceleration - a_prev).abs() <= 10.0 * T * (1.0 + 1e-9),
            "jerk at {k}"
        );
        assert!(
            p.acceleration.abs() <= 0.5 * (1.0 + 1e-9),
            "acceleration at {k}"
        );
        a_prev = p.acceleration;
        v_peak = v_peak.max(p.speed.abs());
        undershoot = undershoot.min(p.position + 0.01);
        k += 1;
        assert!(k < 200_000, "arrives");
    }
    assert!(v_peak <= 0.1 * (1.0 + 1e-3) && v_peak > 0.099, "{v_peak}");
    assert!(undershoot > -1e-6, "passes the target by {undershoot}");
    // 60 mm at 0.1 m/s with 0.25 s of acceleration: about 0.85 s.
    let time = k as f64 * T;
    assert!(time > 0.8 && time < 1.3, "{time} s");
}

#[test]
fn enable_takes_disabled_to_standstill_holding_and_disable_turns_the_torque_off() {
    let mut m = machine(machine_params());
    let mut toy = Toy::at(0.02);
    assert_eq!(m.state(), DriveState::Disabled);
    assert!(
        m.command(DriveCommand::Approach).is_err(),
        "no approach while disabled"
    );
    let outs = run(&mut m, &mut toy, 100, 3000.0, |_, _| {});
    assert!(outs.iter().all(|o| o.drive.force_command == 0.0));
    m.command(DriveCommand::Enable).unwrap();
    // A push of 500 N on the held roll: the position loop holds it (x within 0.3 mm).
    for _ in 0..8000 {
        let out = m.step(&inputs(toy.x, 3000.0, 0.0));
        toy.step(out.drive.force_command - 500.0);
        assert_eq!(out.state, S(DriveState::Standstill));
    }
    assert!((toy.x - 0.02).abs() < 3e-4, "{}", toy.x);
    m.command(DriveCommand::Disable).unwrap();
    let out = m.step(&inputs(toy.x, 3000.0, 0.0));
    assert_eq!(
        (out.state, out.drive.force_command),
        (S(DriveState::Disabled), 0.0)
    );
}

/// Enable at park, approach until contact, press `force_set`; the outputs of every sample.
fn approach_and_press(
    p: StateMachineParams,
    force_set: f64,
    samples: usize,
) -> (Vec<StateMachineOutputs>, Toy, DriveStateMachine) {
    let mut m = machine(p);
    let mut toy = Toy::at(p.park_position);
    m.command(DriveCommand::Enable).unwrap();
    let outs = run(&mut m, &mut toy, samples, force_set, |k, m| {
        if k == 10 {
            m.command(DriveCommand::Approach).unwrap();
        }
    });
    (outs, toy, m)
}

#[test]
fn approach_detects_contact_from_force_and_switches_to_pressing_bumplessly() {
    let p = StateMachineParams {
        force_ramp_up: 20_000.0,
        ..machine_params()
    };
    let (outs, toy, _) = approach_and_press(p, 3000.0, 8 * 8000);
    assert_eq!(
        state_sequence(&outs),
        [
            S(DriveState::Standstill),
            S(DriveState::Approach),
            S(DriveState::Pressing)
        ]
    );
    let k = outs
        .iter()
        .position(|o| o.state == S(DriveState::Pressing))
        .unwrap();
    let before = outs[k - 1].drive.force_command;
    // Contact from force: the position loop pushing with the contact force.
    assert!(
        outs[k].drive.force_command >= 800.0,
        "{}",
        outs[k].drive.force_command
    );
    // Bumpless: no step at the switch beyond a normal sample's change (the ramp's 2.5 N).
    for j in k - 5..k + 5 {
        let step = (outs[j + 1].drive.force_command - outs[j].drive.force_command).abs();
        assert!(
            step < 10.0,
            "force step {step} N at sample {j} (switch at {k}, {before} N)"
        );
    }
    // From the contact force the set point rises at 20 kN/s to 3 kN and the nip follows.
    let f0 = outs[k].drive.force_set_ramped;
    let rise = (3000.0 - f0) / 20_000.0;
    let n = (rise / T) as usize;
    assert!(
        (outs[k + n / 2].drive.force_set_ramped - (f0 + 20_000.0 * T * (n / 2) as f64)).abs()
            < 1e-6
    );
    assert_eq!(outs[k + n + 2].drive.force_set_ramped, 3000.0);
    assert!(
        (toy.nip_force() - 3000.0).abs() < 10.0,
        "nip {}",
        toy.nip_force()
    );
    assert!(outs.last().unwrap().drive.in_force == 1);
}

#[test]
fn approach_detects_contact_from_position() {
    let p = StateMachineParams {
        contact_force: f64::INFINITY,
        contact_position: 0.001,
        ..machine_params()
    };
    let (outs, _, _) = approach_and_press(p, 3000.0, 3 * 8000);
    let k = outs
        .iter()
        .position(|o| o.state == S(DriveState::Pressing))
        .unwrap();
    // Switched at the first sample whose position (the encoder before the step) was ≤ 1 mm.
    assert!(
        outs[k].position_ref < 0.0011 + 1e-12,
        "{}",
        outs[k].position_ref
    );
    assert!(outs[k - 1].state == S(DriveState::Approach));
}

#[test]
fn retract_from_pressing_is_bumpless_and_ends_at_park_in_standstill() {
    let p = StateMachineParams {
        force_ramp_down: 10_000.0,
        ..machine_params()
    };
    let (_, mut toy, mut m) = approach_and_press(p, 3000.0, 4 * 8000);
    assert_eq!(m.state(), DriveState::Pressing);
    let outs = run(&mut m, &mut toy, 4 * 8000, 3000.0, |k, m| {
        if k == 1 {
            m.command(DriveCommand::Retract).unwrap();
        }
    });
    assert_eq!(
        state_sequence(&outs),
        [
            S(DriveState::Pressing),
            S(DriveState::Retract),
            S(DriveState::Standstill)
        ]
    );
    for w in outs.windows(2).take(200) {
        let step = (w[1].drive.force_command - w[0].drive.force_command).abs();
        assert!(step < 20.0, "force step {step} N after the retract command");
    }
    assert!((toy.x - 0.02).abs() < 1e-4, "at park: {}", toy.x);
}

#[test]
fn roll_change_moves_away_waits_and_approaches_the_new_roll() {
    let p = StateMachineParams {
        roll_change_dwell: 0.5,
        ..machine_params()
    };
    let (_, mut toy, mut m) = approach_and_press(p, 3000.0, 3 * 8000);
    let outs = run(&mut m, &mut toy, 5 * 8000, 3000.0, |k, m| {
        if k == 1 {
            m.command(DriveCommand::RollChange).unwrap();
        }
    });
    assert_eq!(
        state_sequence(&outs),
        [
            S(DriveState::Pressing),
            S(DriveState::RollChange),
            S(DriveState::Approach),
            S(DriveState::Pressing)
        ]
    );
    // It waited at the roll-change position for the dwell.
    let waiting = outs
        .iter()
        .filter(|o| {
            o.state == S(DriveState::RollChange) && o.position_ref == 0.01 && o.speed_ref == 0.0
        })
        .count();
    assert!(
        (waiting as f64 * T - 0.5).abs() < 2.0 * T,
        "{waiting} samples"
    );
}

/// A machine pressing at a fixed position from a steady state.
fn pressing(p: StateMachineParams, force: f64) -> DriveStateMachine {
    let mut m = machine(p);
    m.start_pressing(0.0, 0.0, force, 0.0);
    m
}

#[test]
fn force_set_point_rises_and_falls_at_separate_rates_and_ramps_change_at_run_time() {
    let p = StateMachineParams {
        force_ramp_up: 8000.0,    // 1 N per sample
        force_ramp_down: 16000.0, // 2 N per sample
        ..machine_params()
    };
    let mut m = pressing(p, 1000.0);
    let o = m.step(&inputs(0.0, 1100.0, 0.0));
    assert!((o.drive.force_set_ramped - 1001.0).abs() < 1e-9 && o.drive.in_force == 0);
    for _ in 0..99 {
        m.step(&inputs(0.0, 1100.0, 0.0));
    }
    let o = m.step(&inputs(0.0, 1100.0, 0.0));
    assert_eq!((o.drive.force_set_ramped, o.drive.in_force), (1100.0, 1));
    assert!((o.drive.force_command - 1100.0).abs() < 1e-9);
    let o = m.step(&inputs(0.0, 1000.0, 0.0));
    assert!(
        (o.drive.force_set_ramped - 1098.0).abs() < 1e-9,
        "falls at its own rate"
    );
    // At run time: a slower fall (0.5 N per sample); an invalid rate refused by name, old kept.
    m.set_ramps(8000.0, 4000.0, f64::INFINITY, f64::INFINITY)
        .unwrap();
    let o = m.step(&inputs(0.0, 1000.0, 0.0));
    assert!((o.drive.force_set_ramped - 1097.5).abs() < 1e-9);
    let e = m
        .set_ramps(8000.0, -1.0, f64::INFINITY, f64::INFINITY)
        .unwrap_err();
    assert_eq!(
        (e, e.name(), e.code()),
        (
            StateMachineParamError::ForceRampDown,
            "force_ramp_down",
            -24
        )
    );
    let o = m.step(&inputs(0.0, 1000.0, 0.0));
    assert!((o.drive.force_set_ramped - 1097.0).abs() < 1e-9);
}

#[test]
fn damping_constant_rises_and_falls_at_its_own_rates() {
    let p = StateMachineParams {
        damping_ramp_up: 8e6, // 1000 N·s/m per sample
        damping_ramp_down: f64::INFINITY,
        ..machine_params()
    };
    let mut m = pressing(p, 1000.0);
    let o = m.step(&inputs(0.0, 1000.0, 5000.0));
    assert_eq!(o.damping_constant_ramped, 1000.0);
    for _ in 0..10 {
        m.step(&inputs(0.0, 1000.0, 5000.0));
    }
    let o = m.step(&inputs(0.0, 1000.0, 5000.0));
    assert_eq!(o.damping_constant_ramped, 5000.0);
    let o = m.step(&inputs(0.0, 1000.0, 0.0));
    assert_eq!(o.damping_constant_ramped, 0.0, "a step down");
}

#[test]
fn pressing_with_equal_rates_is_the_controller_with_its_ramp_bit_for_bit() {
    let d = DriveParams {
        force_ramp: 20_000.0,
        computation_delay: 1,
        speed_filter_time_constant: 1e-3,
        suppression_time_constant: 0.5,
        ..DriveParams::ideal(T)
    };
    let mut c = DriveController::new(d).unwrap();
    c.reset(0.0, 1e-4, 2000.0);
    let p = StateMachineParams {
        force_ramp_up: 20_000.0,
        force_ramp_down: 20_000.0,
        ..StateMachineParams::defaults()
    };
    let mut m = DriveStateMachine::new(
        DriveParams {
            force_ramp: f64::INFINITY,
            ..d
        },
        p,
    )
    .unwrap();
    m.start_pressing(0.0, 1e-4, 2000.0, 3000.0);
    for k in 0..4000 {
        let x = 1e-4 * k as f64 * T + 1e-5 * (k as f64 * 0.05).sin();
        let f = if k < 2000 { 3000.0 } else { 1500.0 };
        let a = c.step(&DriveInputs {
            position: x,
            force_set: f,
            damping_constant: 3000.0,
            damping_enabled: 1,
        });
        let b = m.step(&inputs(x, f, 3000.0)).drive;
        assert_eq!(
            (a.force_command, a.force_set_ramped, a.damping_force),
            (b.force_command, b.force_set_ramped, b.damping_force),
            "sample {k}"
        );
    }
}

#[test]
fn encoder_jump_turns_the_torque_off_and_acknowledge_presses_again_from_zero() {
    let p = StateMachineParams {
        encoder_jump_limit: 1e-3,
        force_ramp_up: 8000.0,
        ..machine_params()
    };
    let mut m = pressing(p, 1000.0);
    m.step(&inputs(0.0, 1000.0, 0.0));
    let o = m.step(&inputs(0.005, 1000.0, 0.0));
    assert_eq!(
        (o.state, o.fault, o.reaction),
        (
            S(DriveState::Fault),
            Fault::EncoderJump as u8,
            Reaction::TorqueOff as u8
        )
    );
    assert_eq!(o.drive.force_command, 0.0);
    assert!(
        m.command(DriveCommand::Retract).is_err(),
        "blocked until acknowledged"
    );
    m.command(DriveCommand::Acknowledge).unwrap();
    let o = m.step(&inputs(0.005, 1000.0, 0.0));
    assert_eq!((o.state, o.fault), (S(DriveState::Pressing), 0));
    assert!(
        (o.drive.force_command - 1.0).abs() < 1e-9,
        "ramps up from 0: {}",
        o.drive.force_command
    );
}

#[test]
fn following_error_turns_the_torque_off_and_acknowledge_holds_at_standstill() {
    let p = StateMachineParams {
        following_error_limit: 1e-3,
        ..machine_params()
    };
    let mut m = machine(p);
    m.start_standstill(0.0);
    m.command(DriveCommand::Retract).unwrap();
    // The roll is stuck where it stands: the error grows as the profile moves on.
    let mut fault_at = None;
    for k in 0..8000 {
        let o = m.step(&inputs(0.0, 3000.0, 0.0));
        if o.state == S(DriveState::Fault) {
            assert_eq!(
                (o.fault, o.reaction),
                (Fault::FollowingError as u8, Reaction::TorqueOff as u8)
            );
            assert_eq!(o.drive.force_command, 0.0);
            fault_at = Some(k);
            break;
        }
    }
    assert!(fault_at.is_some());
    m.command(DriveCommand::Acknowledge).unwrap();
    let o = m.step(&inputs(0.0, 3000.0, 0.0));
    assert_eq!((o.state, o.fault), (S(DriveState::Standstill), 0));
    assert_eq!(o.position_ref, 0.0, "holds where it stands");
}

#[test]
fn frozen_encoder_while_the_profile_moves_turns_the_torque_off() {
    let p = StateMachineParams {
        encoder_frozen_time: 0.01,
        ..machine_params()
    };
    let mut m = machine(p);
    m.start_standstill(0.02);
    m.command(DriveCommand::Retract).unwrap(); // already at park: the profile rests, no fault
    for _ in 0..800 {
        assert_eq!(m.step(&inputs(0.02, 0.0, 0.0)).fault, 0);
    }
    m.command(DriveCommand::Approach).unwrap();
    let outs: Vec<_> = (0..800).map(|_| m.step(&inputs(0.02, 0.0, 0.0))).collect();
    let k = outs
        .iter()
        .position(|o| o.fault == Fault::EncoderFrozen as u8)
        .expect("frozen");
    assert_eq!(outs[k].drive.force_command, 0.0);
    // Counted from the first sample the profile moved: longer than 0.01 s = 80 samples.
    assert_eq!(k, 80);
}

#[test]
fn force_at_its_limit_too_long_retracts_to_park() {
    let d = DriveParams {
        peak_force: 2000.0,
        ..drive_params()
    };
    let p = StateMachineParams {
        force_limit_time: 0.1,
        force_ramp_down: 10_000.0,
        ..machine_params()
    };
    let mut m = DriveStateMachine::new(d, p).unwrap();
    let mut toy = Toy::at(0.02);
    m.command(DriveCommand::Enable).unwrap();
    m.command(DriveCommand::Approach).unwrap();
    let outs = run(&mut m, &mut toy, 5 * 8000, 3000.0, |_, _| {});
    let k = outs
        .iter()
        .position(|o| o.state == S(DriveState::Fault))
        .unwrap();
    assert_eq!(
        (outs[k].fault, outs[k].reaction),
        (Fault::ForceAtLimit as u8, Reaction::Retract as u8)
    );
    let limited_from = outs
        .iter()
        .position(|o| o.drive.limited == 1 && o.state == S(DriveState::Pressing))
        .unwrap();
    assert!(
        ((k - limited_from) as f64 * T - 0.1).abs() < 2.0 * T,
        "{k} {limited_from}"
    );
    assert!((toy.x - 0.02).abs() < 1e-4, "retracted to park: {}", toy.x);
    assert_eq!(
        m.state(),
        DriveState::Fault,
        "holding at park until acknowledged"
    );
    m.command(DriveCommand::Acknowledge).unwrap();
    m.step(&inputs(toy.x, 3000.0, 0.0));
    assert_eq!(m.state(), DriveState::Standstill);
}

#[test]
fn bouncing_holds_the_force_and_acknowledge_resumes_the_set_point() {
    let p = StateMachineParams {
        bounce_speed: 0.01,
        force_ramp_up: 8000.0,
        ..machine_params()
    };
    let mut m = pressing(p, 1000.0);
    m.step(&inputs(0.0, 1000.0, 1000.0));
    // The roll thrown off at 0.05 m/s.
    let mut x = 0.0;
    let mut o = m.step(&inputs(x, 1000.0, 1000.0));
    for _ in 0..20 {
        x += 0.05 * T;
        o = m.step(&inputs(x, 2000.0, 1000.0));
    }
    assert_eq!(
        (o.state, o.fault, o.reaction),
        (
            S(DriveState::Fault),
            Fault::Bouncing as u8,
            Reaction::HoldForce as u8
        )
    );
    assert!(
        o.drive.force_command > 1000.0,
        "still pressing (and damping)"
    );
    let held = o.drive.force_set_ramped;
    assert!(held < 1010.0, "{held}");
    for _ in 0..100 {
        x += 0.05 * T;
        o = m.step(&inputs(x, 2000.0, 1000.0));
    }
    assert_eq!(o.drive.force_set_ramped, held, "set point frozen");
    for _ in 0..100 {
        m.step(&inputs(x, 2000.0, 1000.0)); // back in contact, at rest
    }
    m.command(DriveCommand::Acknowledge).unwrap();
    let o = m.step(&inputs(x, 2000.0, 1000.0));
    assert_eq!(o.state, S(DriveState::Pressing));
    assert!(
        (o.drive.force_set_ramped - held - 1.0).abs() < 1e-9,
        "ramps on from the held value"
    );
}

#[test]
fn set_point_watchdog_holds_the_force_until_acknowledged() {
    let p = StateMachineParams {
        watchdog_time: 0.01,
        ..machine_params()
    };
    let mut m = pressing(p, 1000.0);
    let mut stale = inputs(0.0, 1500.0, 0.0);
    stale.set_point_alive = 0;
    let outs: Vec<_> = (0..200).map(|_| m.step(&stale)).collect();
    let k = outs
        .iter()
        .position(|o| o.fault == Fault::SetPointWatchdog as u8)
        .unwrap();
    assert_eq!(k, 80, "longer than 10 ms = 80 samples");
    assert_eq!(outs[k + 1].drive.force_command, outs[k].drive.force_command);
    m.command(DriveCommand::Acknowledge).unwrap();
    assert_eq!(
        m.step(&inputs(0.0, 1500.0, 0.0)).state,
        S(DriveState::Pressing)
    );
}

#[test]
fn controller_error_turns_the_torque_off_with_its_reason() {
    let d = DriveParams {
        velocity_limit: 0.1,
        ..drive_params()
    };
    let mut m = DriveStateMachine::new(d, machine_params()).unwrap();
    m.start_pressing(0.0, 0.0, 1000.0, 0.0);
    let mut x = 0.0;
    let mut o = m.step(&inputs(x, 1000.0, 0.0));
    for _ in 0..100 {
        x += 1.0 * T;
        o = m.step(&inputs(x, 1000.0, 0.0));
    }
    assert_eq!(
        (o.fault, o.reaction),
        (Fault::Controller as u8, Reaction::TorqueOff as u8)
    );
    assert_eq!(o.drive.error_code, ErrorReason::VelocityLimit as u8);
    assert_eq!(o.drive.force_command, 0.0);
    let o = m.step(&inputs(f64::NAN, f64::NAN, -1.0));
    assert!(o.drive.force_command == 0.0 && o.position_ref.is_finite());
}

#[test]
fn every_state_machine_parameter_outside_its_range_is_refused_by_name() {
    use StateMachineParamError as E;
    let ok = machine_params();
    let cases: [(StateMachineParams, E); 16] = [
        (
            StateMachineParams {
                force_ramp_up: 0.0,
                ..ok
            },
            E::ForceRampUp,
        ),
        (
            StateMachineParams {
                force_ramp_down: f64::NAN,
                ..ok
            },
            E::ForceRampDown,
        ),
        (
            StateMachineParams {
                damping_ramp_up: -1.0,
                ..ok
            },
            E::DampingRampUp,
        ),
        (
            StateMachineParams {
                damping_ramp_down: 0.0,
                ..ok
            },
            E::DampingRampDown,
        ),
        (
            StateMachineParams {
                park_position: f64::INFINITY,
                ..ok
            },
            E::ParkPosition,
        ),
        (
            StateMachineParams {
                approach_position: 0.03,
                ..ok
            },
            E::ApproachPosition,
        ),
        (
            StateMachineParams {
                roll_change_position: 0.05,
                ..ok
            },
            E::RollChangePosition,
        ),
        (
            StateMachineParams {
                roll_change_dwell: -1.0,
                ..ok
            },
            E::RollChangeDwell,
        ),
        (
            StateMachineParams {
                contact_position: f64::INFINITY,
                ..ok
            },
            E::ContactPosition,
        ),
        (
            StateMachineParams {
                contact_force: 0.0,
                ..ok
            },
            E::ContactForce,
        ),
        (
            StateMachineParams {
                approach_speed: f64::INFINITY,
                ..ok
            },
            E::ApproachSpeed,
        ),
        (
            StateMachineParams {
                max_jerk: 0.0,
                ..ok
            },
            E::MaxJerk,
        ),
        (
            StateMachineParams {
                position_gain: -1.0,
                ..ok
            },
            E::PositionGain,
        ),
        (
            StateMachineParams {
                following_error_limit: 0.0,
                ..ok
            },
            E::FollowingErrorLimit,
        ),
        (
            StateMachineParams {
                bounce_speed: f64::NAN,
                ..ok
            },
            E::BounceSpeed,
        ),
        (
            StateMachineParams {
                watchdog_time: -0.1,
                ..ok
            },
            E::WatchdogTime,
        ),
    ];
    for (p, e) in cases {
        let got = DriveStateMachine::new(drive_params(), p).unwrap_err();
        assert_eq!(got, StateMachineError::StateMachine(e), "{}", e.name());
        assert!(e.value(&p).is_nan() || e.value(&p) != e.value(&ok) || e == E::ApproachPosition);
    }
    // Codes continue ParamError's numbering.
    assert_eq!(
        E::ForceRampUp.code(),
        ParamError::ComputationDelay.code() - 1
    );
    assert_eq!(E::WatchdogTime.code(), -45);
    let bad_drive = DriveParams {
        sample_time: 0.0,
        ..drive_params()
    };
    assert_eq!(
        DriveStateMachine::new(bad_drive, ok).unwrap_err().code(),
        -10
    );
}

#[test]
fn commands_are_refused_where_the_state_does_not_take_them() {
    let mut m = machine(machine_params());
    for c in [
        DriveCommand::Approach,
        DriveCommand::Retract,
        DriveCommand::RollChange,
    ] {
        assert_eq!(
            m.command(c),
            Err(CommandRefused {
                command: c,
                state: DriveState::Disabled
            })
        );
    }
    let mut m = pressing(machine_params(), 1000.0);
    assert!(
        m.command(DriveCommand::Approach).is_err(),
        "already pressing"
    );
    assert!(m.command(DriveCommand::Enable).is_err());
    assert_eq!(DriveCommand::from_code(3), Some(DriveCommand::Approach));
    assert_eq!(DriveCommand::from_code(0), None);
    assert_eq!(DriveCommand::from_code(7), None);
}

#[test]
fn state_machine_c_abi_layout_matches_the_header() {
    // The offsets tests/c/test_state_machine.c pins on the C side.
    use core::mem::{offset_of, size_of};
    use ffi::CrStateMachineParams as P;
    assert_eq!(offset_of!(P, params), 8);
    assert_eq!(
        offset_of!(P, params) + offset_of!(StateMachineParams, park_position),
        40
    );
    assert_eq!(
        offset_of!(P, params) + offset_of!(StateMachineParams, contact_force),
        80
    );
    assert_eq!(
        offset_of!(P, params) + offset_of!(StateMachineParams, watchdog_time),
        184
    );
    assert_eq!(size_of::<P>(), 192);
    assert_eq!(offset_of!(StateMachineInputs, set_point_alive), 32);
    assert_eq!(offset_of!(StateMachineOutputs, damping_constant_ramped), 48);
    assert_eq!(offset_of!(StateMachineOutputs, following_error), 72);
    assert_eq!(offset_of!(StateMachineOutputs, state), 80);
    assert_eq!(offset_of!(StateMachineOutputs, reaction), 82);
}

#[test]
fn profile_limits_are_bounded_so_its_arithmetic_stays_finite() {
    use StateMachineParamError as E;
    let ok = machine_params();
    for (p, e) in [
        (
            StateMachineParams {
                max_jerk: 1e-9,
                ..ok
            },
            E::MaxJerk,
        ),
        (
            StateMachineParams {
                max_acceleration: 1e7,
                ..ok
            },
            E::MaxAcceleration,
        ),
        (
            StateMachineParams {
                max_speed: 1e4,
                ..ok
            },
            E::MaxSpeed,
        ),
        (
            StateMachineParams {
                park_position: 2e3,
                ..ok
            },
            E::ParkPosition,
        ),
    ] {
        assert_eq!(p.validate(), Err(e), "{}", e.name());
    }
}

/// A machine in `state` (Fault: a held watchdog fault while pressing).
fn in_state(state: DriveState) -> DriveStateMachine {
    let p = StateMachineParams {
        watchdog_time: 0.001,
        ..machine_params()
    };
    let mut m = machine(p);
    match state {
        DriveState::Disabled => {}
        DriveState::Pressing => m.start_pressing(0.0, 0.0, 1000.0, 0.0),
        DriveState::Fault => {
            m.start_pressing(0.0, 0.0, 1000.0, 0.0);
            let mut stale = inputs(0.0, 1000.0, 0.0);
            stale.set_point_alive = 0;
            for _ in 0..20 {
                m.step(&stale);
            }
        }
        _ => {
            m.start_standstill(0.0);
            match state {
                DriveState::Approach => m.command(DriveCommand::Approach).unwrap(),
                DriveState::Retract => m.command(DriveCommand::Retract).unwrap(),
                DriveState::RollChange => m.command(DriveCommand::RollChange).unwrap(),
                _ => {}
            }
        }
    }
    assert_eq!(m.state(), state);
    m
}

#[test]
fn every_command_in_every_state_is_taken_or_refused_as_documented() {
    use DriveCommand as C;
    use DriveState::*;
    // (state, command, the state after it; None: refused). docs/controller.md.
    let table: [(DriveState, [Option<DriveState>; 6]); 7] = [
        //           Enable            Disable         Approach        Retract        RollChange        Acknowledge
        (
            Disabled,
            [
                Some(Standstill),
                Some(Disabled),
                None,
                None,
                None,
                Some(Disabled),
            ],
        ),
        (
            Standstill,
            [
                Some(Standstill),
                Some(Disabled),
                Some(Approach),
                Some(Retract),
                Some(RollChange),
                Some(Standstill),
            ],
        ),
        (
            Approach,
            [
                None,
                Some(Disabled),
                Some(Approach),
                Some(Retract),
                Some(RollChange),
                Some(Approach),
            ],
        ),
        (
            Pressing,
            [
                None,
                Some(Disabled),
                None,
                Some(Retract),
                Some(RollChange),
                Some(Pressing),
            ],
        ),
        (
            Retract,
            [
                None,
                Some(Disabled),
                Some(Approach),
                Some(Retract),
                Some(RollChange),
                Some(Retract),
            ],
        ),
        (
            RollChange,
            [
                None,
                Some(Disabled),
                Some(Approach),
                Some(Retract),
                Some(RollChange),
                Some(RollChange),
            ],
        ),
        (
            Fault,
            [None, Some(Disabled), None, None, None, Some(Pressing)],
        ),
    ];
    let commands = [
        C::Enable,
        C::Disable,
        C::Approach,
        C::Retract,
        C::RollChange,
        C::Acknowledge,
    ];
    for (state, after) in table {
        for (command, expected) in commands.iter().zip(after) {
            let mut m = in_state(state);
            let got = m.command(*command).ok().map(|_| m.state());
            assert_eq!(got, expected, "{command:?} in {state:?}");
            if expected.is_none() {
                assert_eq!(m.state(), state, "a refused {command:?} changes nothing");
            }
        }
    }
    // A latched fault survives Disable and blocks Enable until acknowledged.
    let mut m = in_state(Fault);
    m.command(C::Disable).unwrap();
    assert_eq!(
        (m.state(), m.fault()),
        (Disabled, crate::Fault::SetPointWatchdog)
    );
    assert!(m.command(C::Enable).is_err());
    m.command(C::Acknowledge).unwrap();
    assert_eq!((m.state(), m.fault()), (Disabled, crate::Fault::None));
    m.command(C::Enable).unwrap();
    assert_eq!(m.state(), Standstill);
}
