//! Writes the controller's reference trace for the C test (`tests/c/test_controller.c`):
//! the parameters, then per sample the inputs and the outputs of the Rust controller, every
//! double as the hex of its bits. The C program replays the inputs through the C ABI and
//! requires the same bits: a step response of the force set point with the damping acting,
//! the peak force limit, a velocity trip and its acknowledge.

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
    writeln!(text, "params {} {}", fields.join(" "), p.computation_delay).unwrap();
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
