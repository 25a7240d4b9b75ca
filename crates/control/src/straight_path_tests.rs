//! The straight Pressing path of `DriveStateMachine::step` against the general path
//! (`step_general`, every check of every state): long seeded random sequences of inputs,
//! set-point and ramp changes, commands, parameter changes and NaN / inf / negative values,
//! through every state and fault, must give the same outputs and the same state, bit for bit,
//! after every call.
extern crate std;
use crate::tests::Rng;
use crate::*;
use std::format;
use std::string::String;

const T: f64 = 125e-6;

/// More draws of the tests' seeded generator (`tests::Rng`).
impl Rng {
    fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
    fn pick<T: Copy>(&mut self, values: &[T]) -> T {
        values[(self.next() % values.len() as u64) as usize]
    }
    /// `typical` times a log-uniform factor in [1/scale, scale].
    fn around(&mut self, typical: f64, scale: f64) -> f64 {
        typical * libm::pow(scale, 2.0 * self.uniform() - 1.0)
    }
}

/// Values that break a sample: each must trip or be refused the same way on both paths.
const PATHOLOGICAL: [f64; 8] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    -1.0,
    -0.0,
    0.0,
    1e300,
    -1e300,
];

/// Drive parameters around the paper winder's, each element often ideal or tight: force
/// limits the set point reaches, a thermal estimate that crosses the continuous limit within
/// a run, the I part, the standstill derating, a low velocity limit, with and without delay.
fn drive_params(r: &mut Rng) -> DriveParams {
    let mut p = DriveParams::ideal(T);
    if r.chance(0.7) {
        p.encoder_resolution = r.pick(&[1e-6, 1e-7, 1e-5]);
    }
    if r.chance(0.7) {
        p.speed_filter_time_constant = r.around(5e-4, 4.0);
    }
    if r.chance(0.7) {
        p.suppression_time_constant = r.around(0.2, 10.0);
    }
    if r.chance(0.2) {
        p.integral_time = r.around(0.01, 10.0);
    }
    if r.chance(0.5) {
        p.force_ramp = r.around(2e5, 5.0);
    }
    if r.chance(0.5) {
        p.peak_force = r.around(4000.0, 2.0);
    }
    if r.chance(0.4) {
        p.continuous_force = r.around(3000.0, 2.0);
        p.thermal_time_constant = r.around(0.01, 10.0);
    }
    if r.chance(0.5) {
        p.standstill_derating = 0.3 + 0.7 * r.uniform();
        p.standstill_speed = r.around(1e-3, 10.0);
    }
    if r.chance(0.2) {
        p.velocity_limit = r.around(0.05, 10.0);
    }
    p.computation_delay = r.chance(0.6) as u8;
    p
}

/// State machine parameters: ramps finite or steps, fault limits tight enough to trip in a
/// run or off, contact from position within the encoder's random walk.
fn machine_params(r: &mut Rng) -> StateMachineParams {
    let mut p = StateMachineParams {
        park_position: 0.02,
        approach_position: -0.005,
        roll_change_position: 0.01,
        contact_position: if r.chance(0.5) {
            0.0
        } else {
            f64::NEG_INFINITY
        },
        contact_force: r.around(800.0, 3.0),
        ..StateMachineParams::defaults()
    };
    let rate = |r: &mut Rng, typical: f64| {
        if r.chance(0.4) {
            f64::INFINITY
        } else {
            r.around(typical, 30.0)
        }
    };
    p.force_ramp_up = rate(r, 2e5);
    p.force_ramp_down = rate(r, 2e5);
    p.damping_ramp_up = rate(r, 1e6);
    p.damping_ramp_down = rate(r, 1e6);
    let limit = |r: &mut Rng, typical: f64| {
        if r.chance(0.5) {
            f64::INFINITY
        } else {
            r.around(typical, 10.0)
        }
    };
    p.encoder_jump_limit = limit(r, 2e-3);
    p.following_error_limit = limit(r, 5e-3);
    p.encoder_frozen_time = limit(r, 0.01);
    p.force_limit_time = limit(r, 0.005);
    p.bounce_speed = limit(r, 0.05);
    p.watchdog_time = limit(r, 0.003);
    p
}

/// A force set point: mostly the winder's, sometimes beyond the force limits or below 0.
fn force_target(r: &mut Rng) -> f64 {
    r.pick(&[1500.0, 1500.0, 1500.0, 2200.0, 800.0, 0.0, -300.0, 2e4])
}

fn damping_target(r: &mut Rng) -> f64 {
    r.pick(&[2500.0, 2500.0, 2500.0, 8000.0, 0.0, 1e5])
}

/// A command of the line: mostly the one that moves the drive on toward pressing (and out of
/// it now and then), sometimes any.
fn line_command(r: &mut Rng, m: &DriveStateMachine) -> DriveCommand {
    use DriveCommand as C;
    if r.chance(0.15) {
        return DriveCommand::from_code(1 + (r.next() % 6) as u8).unwrap();
    }
    match m.state() {
        _ if m.fault() != Fault::None => C::Acknowledge,
        DriveState::Disabled => C::Enable,
        DriveState::Pressing => r.pick(&[C::Retract, C::RollChange, C::Acknowledge]),
        _ => C::Approach,
    }
}

/// Every output field's bits.
fn output_bits(o: &StateMachineOutputs) -> [u64; 13] {
    let d = &o.drive;
    [
        d.force_command.to_bits(),
        d.speed_act.to_bits(),
        d.diff_speed.to_bits(),
        d.damping_force.to_bits(),
        d.force_set_ramped.to_bits(),
        u64::from_le_bytes([d.limited, d.in_force, d.error, d.error_code, 0, 0, 0, 0]),
        o.damping_constant_ramped.to_bits(),
        o.position_ref.to_bits(),
        o.speed_ref.to_bits(),
        o.following_error.to_bits(),
        o.state as u64,
        o.fault as u64,
        o.reaction as u64,
    ]
}

/// The whole state, every f64 to its last bit and sign (`{:?}` of a float is its shortest
/// round-trip form, so −0 and 0 differ; the state holds no NaN).
fn state_of(m: &DriveStateMachine) -> String {
    format!("{m:?}")
}

/// One sample through `step` on `fast` and `step_general` on `general`: the same outputs and
/// state, bit for bit. Whether `step` took the straight path, and its outputs.
fn step_both(
    fast: &mut DriveStateMachine,
    general: &mut DriveStateMachine,
    input: &StateMachineInputs,
    what: &str,
) -> (bool, StateMachineOutputs) {
    let straight = {
        let mut probe = *fast;
        probe.step_pressing_steady(input).is_some()
    };
    let out_fast = fast.step(input);
    let out_general = general.step_general(input);
    assert_eq!(
        output_bits(&out_fast),
        output_bits(&out_general),
        "{what}: outputs (straight path: {straight})\n{out_fast:?}\n{out_general:?}"
    );
    assert_eq!(state_of(fast), state_of(general), "{what}: state");
    (straight, out_fast)
}

/// How often each path ran: the comparison must see both many times.
#[derive(Default)]
struct Coverage {
    samples: u64,
    straight: u64,
    general_pressing: u64,
    faults: u64,
    limited: u64,
    states: [u64; 7],
}

/// One seeded sequence of `samples` samples through `fast` (`step`) and `general`
/// (`step_general`), compared after every call.
fn run_sequence(seed: u64, samples: usize, cover: &mut Coverage) {
    let mut r = Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1);
    let drive = drive_params(&mut r);
    let params = machine_params(&mut r);
    let mut fast = DriveStateMachine::new(drive, params).unwrap();
    let mut x = 0.0;
    let mut force_set = 1500.0;
    // Sometimes a damping constant the controller refuses (negative, NaN, inf) from the start.
    let mut b = if r.chance(0.1) {
        r.pick(&PATHOLOGICAL)
    } else {
        2500.0
    };
    match r.next() % 8 {
        0..=5 => fast.start_pressing(x, r.around(1e-4, 10.0), force_set, b),
        6 => fast.start_standstill(x),
        _ => {}
    }
    let mut general = fast;
    let mut speed = 1e-4;
    let mut enabled = 1;
    let mut alive_gap = 0;
    let check = |k: usize, what: &str, f: &DriveStateMachine, g: &DriveStateMachine| {
        assert_eq!(
            state_of(f),
            state_of(g),
            "seed {seed}, sample {k}: state after {what}"
        );
    };
    for k in 0..samples {
        // Between samples: a command, new ramps or new parameters, to both.
        let in_fault = fast.fault() != Fault::None;
        if r.chance(if in_fault { 0.03 } else { 0.004 }) {
            let command = line_command(&mut r, &fast);
            assert_eq!(fast.command(command), general.command(command));
            check(k, "a command", &fast, &general);
        }
        if r.chance(0.001) {
            let p = machine_params(&mut r);
            let rates = [
                p.force_ramp_up,
                p.force_ramp_down,
                p.damping_ramp_up,
                p.damping_ramp_down,
            ];
            assert_eq!(
                fast.set_ramps(rates[0], rates[1], rates[2], rates[3]),
                general.set_ramps(rates[0], rates[1], rates[2], rates[3])
            );
            check(k, "set_ramps", &fast, &general);
        }
        if r.chance(0.001) {
            // A restart where the roll stands, pressing or holding.
            if r.chance(0.5) {
                let (v, f) = (r.around(1e-4, 10.0), force_target(&mut r));
                fast.start_pressing(x, v, f, b);
                general.start_pressing(x, v, f, b);
            } else {
                fast.start_standstill(x);
                general.start_standstill(x);
            }
            check(k, "a restart", &fast, &general);
        }
        if r.chance(0.001) {
            let (d, p) = (drive_params(&mut r), machine_params(&mut r));
            assert_eq!(fast.set_params(d, p), general.set_params(d, p));
            check(k, "set_params", &fast, &general);
        }
        // The encoder: the roll retreating with a vibration, now and then a bounce (fast
        // away from the mill roll), a jump or a pathological reading.
        if r.chance(0.01) {
            speed = r.pick(&[1e-4, -1e-4, 0.0, 2e-3, -0.03, 0.08, 1e-5]);
        }
        x += speed * T + 2e-6 * (r.uniform() - 0.5);
        if r.chance(0.002) {
            x += r.pick(&[5e-3, -5e-3, 0.05]);
        }
        if r.chance(0.003) {
            x = -x; // through the contact position and back
        }
        let position = if r.chance(0.0005) {
            r.pick(&PATHOLOGICAL)
        } else {
            x
        };
        // Set-point targets: mostly held (the ramps reach them), sometimes new or broken.
        if r.chance(0.0015) {
            force_set = force_target(&mut r);
        }
        if r.chance(0.0015) {
            b = damping_target(&mut r);
        }
        if r.chance(0.003) {
            enabled ^= 1;
        }
        if r.chance(0.002) {
            alive_gap = r.next() % 40;
        }
        let set_point_alive = if alive_gap > 0 {
            alive_gap -= 1;
            0
        } else {
            1
        };
        let input = StateMachineInputs {
            drive: DriveInputs {
                position,
                force_set: if r.chance(0.0005) {
                    r.pick(&PATHOLOGICAL)
                } else {
                    force_set
                },
                damping_constant: if r.chance(0.0005) {
                    r.pick(&PATHOLOGICAL)
                } else {
                    b
                },
                damping_enabled: if r.chance(0.001) { 7 } else { enabled },
            },
            set_point_alive,
        };
        let was_pressing = fast.state() == DriveState::Pressing;
        let (straight, out_fast) = step_both(
            &mut fast,
            &mut general,
            &input,
            &format!("seed {seed}, sample {k}"),
        );
        cover.samples += 1;
        cover.straight += straight as u64;
        cover.general_pressing += (was_pressing && !straight) as u64;
        cover.faults += (out_fast.fault != 0) as u64;
        cover.limited += out_fast.drive.limited as u64;
        cover.states[out_fast.state as usize] += 1;
    }
}

#[test]
fn straight_pressing_path_gives_the_general_paths_outputs_and_state_bit_for_bit() {
    let mut cover = Coverage::default();
    for seed in 0..160 {
        run_sequence(seed, 2500, &mut cover);
    }
    // Both paths ran often, in and out of Pressing, with faults and saturated forces: the
    // comparison cannot pass by never taking one of them.
    let n = cover.samples;
    std::println!(
        "samples {n}, straight {}, general pressing {}, faults {}, limited {}, states {:?}",
        cover.straight,
        cover.general_pressing,
        cover.faults,
        cover.limited,
        cover.states
    );
    assert!(
        cover.straight > n / 10,
        "straight path {} of {n}",
        cover.straight
    );
    assert!(
        cover.general_pressing > n / 50,
        "general path while pressing {} of {n}",
        cover.general_pressing
    );
    assert!(cover.faults > n / 50, "faults {} of {n}", cover.faults);
    assert!(cover.limited > n / 200, "limited {} of {n}", cover.limited);
    for (state, count) in cover.states.iter().enumerate() {
        assert!(*count > n / 1000, "state {state}: {count} of {n} samples");
    }
}

#[test]
fn the_winding_sample_takes_the_straight_path() {
    // The paper winder's drive pressing steadily (contact.json): set points at their
    // targets, damping on, forces well within the limits, no fault due.
    let drive = DriveParams {
        encoder_resolution: 1e-6,
        speed_filter_time_constant: 5e-4,
        suppression_time_constant: 2.0,
        force_ramp: 5e4,
        peak_force: 1e4,
        continuous_force: 6000.0,
        standstill_derating: 0.7,
        standstill_speed: 0.01,
        velocity_limit: 1e300,
        computation_delay: 1,
        ..DriveParams::ideal(T)
    };
    let mut m = DriveStateMachine::new(drive, StateMachineParams::defaults()).unwrap();
    m.start_pressing(0.0, 1e-4, 1500.0, 2500.0);
    let mut general = m;
    let mut straight = 0;
    for k in 0..8000 {
        let t = k as f64 * T;
        let x = 1e-4 * t + 2e-5 * libm::sin(2.0 * core::f64::consts::PI * 10.0 * t);
        let input = StateMachineInputs {
            drive: DriveInputs {
                position: x,
                force_set: 1500.0,
                damping_constant: 2500.0,
                damping_enabled: 1,
            },
            set_point_alive: 1,
        };
        straight += step_both(&mut m, &mut general, &input, &format!("sample {k}")).0 as u32;
    }
    assert_eq!(straight, 8000);
}

#[test]
fn a_speed_overflow_with_the_damping_off_trips_on_both_paths() {
    // Encoder steps of 1.25e304 m: speeds of ±1e308 m/s, finite, while the continuous part
    // still holds +1e308 when the speed turns to −1e308: diff_speed overflows, with the
    // damping off (no damping force to show it).
    let drive = DriveParams {
        suppression_time_constant: 20.0 * T,
        ..DriveParams::ideal(T)
    };
    let mut fast = DriveStateMachine::new(drive, StateMachineParams::defaults()).unwrap();
    fast.start_pressing(0.0, 0.0, 1500.0, 2500.0);
    let mut general = fast;
    let step = 1e308 * T;
    let mut positions: std::vec::Vec<f64> = (0..=100).map(|k| k as f64 * step).collect();
    positions.extend([100.0 * step, 99.0 * step, 98.0 * step]);
    let mut tripped = false;
    for (k, x) in positions.into_iter().enumerate() {
        let input = StateMachineInputs {
            drive: DriveInputs {
                position: x,
                force_set: 1500.0,
                damping_constant: 2500.0,
                damping_enabled: 0,
            },
            set_point_alive: 1,
        };
        let out = step_both(&mut fast, &mut general, &input, &format!("sample {k}")).1;
        tripped |= out.drive.error_code == ErrorReason::NonFiniteSpeed as u8;
    }
    assert!(tripped);
}
