use super::*;

const T: f64 = 125e-6;

/// A controller with `p`, started at rest at 0 with no force.
fn started(p: DriveParams) -> DriveController {
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 0.0);
    c
}

/// PI speed controller (T_i = 10 ms) against a 1000 N peak force.
fn with_integral_part() -> DriveParams {
    let mut p = DriveParams::ideal(T);
    p.integral_time = 0.01;
    p.peak_force = 1000.0;
    p
}

fn inputs(position: f64, force_set: f64, b: f64) -> DriveInputs {
    DriveInputs {
        position,
        force_set,
        damping_constant: b,
        damping_enabled: 1,
    }
}

#[test]
fn ideal_damping_force_is_gain_times_speed_plus_set_point() {
    let mut c = started(DriveParams::ideal(T));
    let v = 0.02;
    let mut out = DriveOutputs::default();
    for k in 1..=10 {
        out = c.step(&inputs(v * k as f64 * T, 3000.0, 5000.0));
    }
    assert!((out.speed_act - v).abs() < 1e-12);
    assert!((out.force_command - (3000.0 + 5000.0 * v)).abs() < 1e-9);
    assert_eq!(out.in_force, 1);
}

#[test]
fn suppression_removes_constant_retreat_speed_but_passes_vibration() {
    let mut p = DriveParams::ideal(T);
    p.suppression_time_constant = 0.5;
    let mut c = started(p);
    let v = 1e-3;
    let n = (5.0 / T) as usize; // 10 time constants
    let mut out = DriveOutputs::default();
    for k in 1..=n {
        out = c.step(&inputs(v * k as f64 * T, 0.0, 1.0));
    }
    assert!(out.diff_speed.abs() < 1e-4 * v, "{}", out.diff_speed);
    // A 10 Hz vibration passes the high-pass (corner 0.32 Hz) almost unchanged.
    let f = 10.0;
    let w = 2.0 * core::f64::consts::PI * f;
    let a = 1e-4;
    let mut peak: f64 = 0.0;
    for k in n + 1..=n + (2.0 / T) as usize {
        let t = k as f64 * T;
        out = c.step(&inputs(v * t + a * libm::sin(w * t), 0.0, 1.0));
        if t > 6.5 {
            peak = peak.max(out.diff_speed.abs());
        }
    }
    let expected = a * w; // high-pass gain at 10 Hz: 1/sqrt(1+(1/(wτ))^2) = 0.9995
    assert!(
        (peak / expected - 1.0).abs() < 3e-3,
        "{} vs {}",
        peak,
        expected
    );
}

#[test]
fn reset_to_retreat_speed_starts_without_damping_transient() {
    let mut p = DriveParams::ideal(T);
    p.suppression_time_constant = 2.0;
    let mut c = DriveController::new(p).unwrap();
    let v = 5e-5;
    c.reset(0.0, v, 3000.0);
    let out = c.step(&inputs(v * T, 3000.0, 1e5));
    assert!(out.diff_speed.abs() < 1e-15);
    assert!((out.force_command - 3000.0).abs() < 1e-9);
}

#[test]
fn the_controller_quantises_to_the_count_the_division_gives() {
    // The controller multiplies by a stored 1/resolution: the same counts as
    // round(position / resolution) away from ties (a tie within an ulp may go either way).
    let by_division = |x: f64, r: f64| {
        let counts = x / r;
        (counts + if counts >= 0.0 { 0.5 } else { -0.5 }) as i64 as f64 * r
    };
    for r in [1e-6, 5e-7, 1e-8, 3.3e-6] {
        let mut p = DriveParams::ideal(T);
        p.encoder_resolution = r;
        for k in 0..20_000 {
            // Positions over ±0.2 m, none near a half count.
            let x = (k as f64 * 0.618_033_988_749_895).fract() * 0.4 - 0.2;
            let counts = x / r;
            if (counts.abs().fract() - 0.5).abs() < 1e-6 {
                continue;
            }
            let mut c = DriveController::new(p).unwrap();
            c.reset(x, 0.0, 0.0);
            assert_eq!(c.position_prev, by_division(x, r), "x = {x}, r = {r}");
            assert_eq!(quantise(x, r), by_division(x, r));
        }
    }
}

#[test]
fn quantisation_rounds_half_counts_away_from_zero_and_minus_zero_to_zero() {
    // Exact halves (resolution 0.5 m) in both signs, −0, and counts up to the 4.5e15 bound
    // where the rounded count still goes through an i64: the saturating `as i64` of
    // `count ± 0.5` (with +0.5 for −0) to the bit.
    let reference = |x: f64, r: f64| {
        let counts = x * (1.0 / r);
        if counts.abs() < 4.5e15 {
            (counts + if counts >= 0.0 { 0.5 } else { -0.5 }) as i64 as f64 * r
        } else {
            counts * r
        }
    };
    assert_eq!(quantise(1.25, 0.5), 1.5);
    assert_eq!(quantise(-1.25, 0.5), -1.5);
    assert_eq!(quantise(-0.0, 0.5).to_bits(), 0.0f64.to_bits());
    assert_eq!(quantise(-0.2, 0.5).to_bits(), 0.0f64.to_bits());
    let mut x = 1e-9;
    while x < 1e10 {
        for v in [x, -x, x + 0.25, -x - 0.25, 4.4999e9 + x * 1e-10] {
            for r in [0.5, 1e-6] {
                assert_eq!(
                    quantise(v, r).to_bits(),
                    reference(v, r).to_bits(),
                    "{v}, {r}"
                );
            }
        }
        x *= 1.37;
    }
}

#[test]
fn encoder_quantisation_rounds_to_resolution() {
    assert_eq!(quantise(1.4e-6, 1e-6), 1e-6);
    assert_eq!(quantise(-1.6e-6, 1e-6), -2e-6);
    assert_eq!(quantise(1.234e-6, 0.0), 1.234e-6);
    let mut p = DriveParams::ideal(T);
    p.encoder_resolution = 1e-6;
    let mut c = started(p);
    // 0.3 µm per sample: the quantised speed is a pulse train whose mean is right.
    let mut sum = 0.0;
    let n = 1000;
    for k in 1..=n {
        sum += c.step(&inputs(0.3e-6 * k as f64, 0.0, 0.0)).speed_act;
    }
    let mean = sum / n as f64;
    assert!((mean - 0.3e-6 / T).abs() < 0.01 * 0.3e-6 / T);
}

#[test]
fn speed_filter_is_first_order_lag() {
    let mut p = DriveParams::ideal(T);
    p.speed_filter_time_constant = 1e-3;
    let mut c = started(p);
    let v = 0.01;
    let n = (1e-3 / T) as usize; // one time constant
    let mut out = DriveOutputs::default();
    for k in 1..=n {
        out = c.step(&inputs(v * k as f64 * T, 0.0, 0.0));
    }
    let expected = v * (1.0 - libm::exp(-1.0));
    assert!((out.speed_act - expected).abs() < 1e-9);
}

#[test]
fn force_set_point_ramps_at_the_given_rate() {
    let mut p = DriveParams::ideal(T);
    p.force_ramp = 1e5;
    let mut c = started(p);
    let mut out = c.step(&inputs(0.0, 3000.0, 0.0));
    assert!((out.force_command - 1e5 * T).abs() < 1e-9);
    assert_eq!(out.in_force, 0);
    for _ in 0..300 {
        out = c.step(&inputs(0.0, 3000.0, 0.0));
    }
    assert_eq!(out.force_command, 3000.0);
    assert_eq!(out.in_force, 1);
}

#[test]
fn peak_limit_clamps_and_reports() {
    let mut p = DriveParams::ideal(T);
    p.peak_force = 4000.0;
    let mut c = started(p);
    let out = c.step(&inputs(1.0 * T, 3000.0, 5000.0)); // 3000 + 5000 N demanded
    assert_eq!(out.force_command, 4000.0);
    assert_eq!(out.limited, 1);
    let out = c.step(&inputs(1.0 * T, 3000.0, 5000.0)); // standstill: 3000 N
    assert_eq!(out.force_command, 3000.0);
    assert_eq!(out.limited, 0);
}

#[test]
fn continuous_limit_with_standstill_derating_after_thermal_build_up() {
    let mut p = DriveParams::ideal(T);
    p.peak_force = 10_000.0;
    p.continuous_force = 5000.0;
    p.standstill_derating = 0.7;
    p.standstill_speed = 0.01;
    p.thermal_time_constant = 0.1;
    let mut c = started(p);
    let first = c.step(&inputs(0.0, 8000.0, 0.0));
    assert_eq!(first.force_command, 8000.0); // peak available while cold
    let mut out = first;
    for _ in 0..(1.0 / T) as usize {
        out = c.step(&inputs(0.0, 8000.0, 0.0));
    }
    assert!(
        (out.force_command - 3500.0).abs() < 1e-9,
        "{}",
        out.force_command
    );
    assert_eq!(out.limited, 1);
}

#[test]
fn computation_delay_shifts_command_by_one_sample() {
    let mut p = DriveParams::ideal(T);
    p.computation_delay = 1;
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 100.0);
    let a = c.step(&inputs(0.0, 200.0, 0.0));
    let b = c.step(&inputs(0.0, 300.0, 0.0));
    assert_eq!(a.force_command, 100.0);
    assert_eq!(b.force_command, 200.0);
}

#[test]
fn velocity_limit_trips_error_until_acknowledged() {
    let mut p = DriveParams::ideal(T);
    p.velocity_limit = 0.5;
    let mut c = started(p);
    let out = c.step(&inputs(1.0 * T, 1000.0, 0.0)); // 1 m/s
    assert_eq!(out.error, 1);
    assert_eq!(out.force_command, 0.0);
    let out = c.step(&inputs(1.0 * T, 1000.0, 0.0)); // standing again, still in error
    assert_eq!(out.error, 1);
    assert_eq!(out.force_command, 0.0);
    c.acknowledge();
    let out = c.step(&inputs(1.0 * T, 1000.0, 0.0));
    assert_eq!(out.error, 0);
    assert_eq!(out.force_command, 1000.0);
}

#[test]
fn integral_part_has_anti_windup() {
    let mut c = started(with_integral_part());
    // Constant speed 0.1 m/s for 1 s with B_L 1e4: the I part would grow to 1e5 N unlimited.
    let mut x = 0.0;
    for _ in 0..(1.0 / T) as usize {
        x += 0.1 * T;
        c.step(&inputs(x, 0.0, 1e4));
    }
    // Standing still: the command leaves the limit at once instead of unwinding for seconds.
    let out = c.step(&inputs(x, 0.0, 1e4));
    assert!(out.force_command < 1000.0, "{}", out.force_command);
}

#[test]
fn c_abi_round_trip() {
    let p = ffi::CrDriveParams::new(DriveParams::ideal(T));
    let mut storage = core::mem::MaybeUninit::<DriveController>::uninit();
    let ctrl = storage.as_mut_ptr();
    unsafe {
        assert_eq!(ffi::cr_drive_init(ctrl, &p), 0);
        assert_eq!(ffi::cr_drive_reset(ctrl, 0.0, 0.0, 0.0), 0);
        let mut out = DriveOutputs::default();
        let inp = inputs(0.01 * T, 500.0, 1000.0);
        assert_eq!(ffi::cr_drive_step(ctrl, &inp, &mut out), 0);
        assert!((out.force_command - 510.0).abs() < 1e-9);
        assert_eq!(ffi::cr_drive_init(core::ptr::null_mut(), &p), -1);
        let bad = ffi::CrDriveParams::new(DriveParams::ideal(0.0));
        assert_eq!(
            ffi::cr_drive_init(ctrl, &bad),
            ParamError::SampleTime.code()
        );
    }
    assert_eq!(
        ffi::cr_drive_controller_size(),
        core::mem::size_of::<DriveController>()
    );
}

// ---- issue 7: written before the fixes ----

fn ramped_params(limit: f64) -> DriveParams {
    let mut p = DriveParams::ideal(T);
    p.force_ramp = 1e4; // 1.25 N per sample
    p.peak_force = limit;
    p
}

#[test]
fn init_refuses_negative_or_nan_force_ramp_and_peak_force() {
    for (field, value) in [
        ("force_ramp", -1.0),
        ("force_ramp", f64::NAN),
        ("peak_force", -1.0),
        ("peak_force", f64::NAN),
    ] {
        let mut p = DriveParams::ideal(T);
        match field {
            "force_ramp" => p.force_ramp = value,
            _ => p.peak_force = value,
        }
        let mut storage = core::mem::MaybeUninit::<DriveController>::uninit();
        let code = unsafe { ffi::cr_drive_init(storage.as_mut_ptr(), &ffi::CrDriveParams::new(p)) };
        assert!(code < 0, "{field} = {value} accepted");
    }
}

#[test]
fn nan_position_trips_the_error_state_and_keeps_the_command_finite() {
    let mut p = DriveParams::ideal(T);
    p.speed_filter_time_constant = 1e-3;
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 1000.0);
    let out = c.step(&inputs(f64::NAN, 1000.0, 5000.0));
    assert_eq!(out.error, 1);
    assert_eq!(out.force_command, 0.0);
    for _ in 0..10 {
        let out = c.step(&inputs(0.0, 1000.0, 5000.0));
        assert!(out.force_command.is_finite() && out.speed_act.is_finite());
    }
    c.acknowledge();
    let out = c.step(&inputs(0.0, 1000.0, 5000.0));
    assert_eq!(out.error, 0);
    assert_eq!(out.force_command, 1000.0);
}

#[test]
fn nan_set_point_trips_and_does_not_stick_after_acknowledge() {
    let mut c = started(DriveParams::ideal(T));
    let out = c.step(&inputs(0.0, f64::NAN, 0.0));
    assert_eq!(out.error, 1);
    assert_eq!(out.force_command, 0.0);
    c.acknowledge();
    let out = c.step(&inputs(0.0, 800.0, 0.0));
    assert_eq!(out.error, 0);
    assert_eq!(out.force_command, 800.0);
    assert_eq!(out.force_set_ramped, 800.0);
}

#[test]
fn infinite_damping_constant_trips_and_keeps_the_command_finite() {
    let mut c = started(DriveParams::ideal(T));
    let out = c.step(&inputs(1e-6, 500.0, f64::INFINITY));
    assert_eq!(out.error, 1);
    assert_eq!(out.force_command, 0.0);
}

#[test]
fn after_acknowledge_the_force_ramps_up_from_zero() {
    let mut p = ramped_params(f64::INFINITY);
    p.velocity_limit = 0.5;
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 1500.0);
    assert_eq!(c.step(&inputs(1.0 * T, 1500.0, 0.0)).error, 1); // 1 m/s
    for _ in 0..1000 {
        c.step(&inputs(1.0 * T, 1500.0, 0.0));
    }
    c.acknowledge();
    let out = c.step(&inputs(1.0 * T, 1500.0, 0.0));
    assert_eq!(out.error, 0);
    assert!(
        (out.force_command - 1.25).abs() < 1e-9,
        "{}",
        out.force_command
    );
    let out = c.step(&inputs(1.0 * T, 1500.0, 0.0));
    assert!((out.force_command - 2.5).abs() < 1e-9);
}

#[test]
fn lowering_the_set_point_below_the_limit_gives_the_set_point_with_integral_part() {
    let mut c = started(with_integral_part());
    let mut out = DriveOutputs::default();
    for _ in 0..1000 {
        out = c.step(&inputs(0.0, 1500.0, 1e4));
    }
    assert_eq!(out.force_command, 1000.0);
    assert_eq!(out.limited, 1, "1000 of 1500 N delivered without the flag");
    assert_eq!(out.in_force, 0);
    for _ in 0..(0.1 / T) as usize {
        out = c.step(&inputs(0.0, 800.0, 1e4));
    }
    assert!(
        (out.force_command - 800.0).abs() < 1e-9,
        "{}",
        out.force_command
    );
    assert_eq!(out.limited, 0);
    assert_eq!(out.in_force, 1);
}

#[test]
fn integral_part_does_not_act_while_damping_is_disabled() {
    let mut c = started(with_integral_part());
    let mut off = inputs(0.0, 1500.0, 1e4);
    off.damping_enabled = 0;
    for _ in 0..100 {
        c.step(&off);
    }
    // Switching damping on at standstill with the set point lowered: no stored I part.
    let out = c.step(&inputs(0.0, 800.0, 1e4));
    assert_eq!(out.force_command, 800.0);
    assert_eq!(out.damping_force, 0.0);
}

#[test]
fn integral_part_integrates_back_out_of_the_limit_at_once() {
    // Saturated by a moving roll: the I part freezes instead of growing, so it unwinds as soon
    // as the speed reverses.
    let mut c = started(with_integral_part());
    let mut x = 0.0;
    for _ in 0..(1.0 / T) as usize {
        x += 0.2 * T; // P part alone 2000 N: saturated throughout
        c.step(&inputs(x, 0.0, 1e4));
    }
    x -= 0.01 * T;
    let out = c.step(&inputs(x, 0.0, 1e4)); // -0.01 m/s: P part -100 N
    assert!(out.force_command < 0.0, "{}", out.force_command);
}

#[test]
fn c_abi_layout_matches_the_header() {
    use core::mem::offset_of;
    use ffi::CrDriveParams;
    // The same offsets are asserted at compile time in tests/c/test_controller.c.
    assert_eq!(offset_of!(CrDriveParams, struct_size), 0);
    assert_eq!(offset_of!(CrDriveParams, reserved), 4);
    let params = offset_of!(CrDriveParams, params);
    let p = [
        offset_of!(DriveParams, sample_time),
        offset_of!(DriveParams, encoder_resolution),
        offset_of!(DriveParams, speed_filter_time_constant),
        offset_of!(DriveParams, suppression_time_constant),
        offset_of!(DriveParams, integral_time),
        offset_of!(DriveParams, force_ramp),
        offset_of!(DriveParams, peak_force),
        offset_of!(DriveParams, continuous_force),
        offset_of!(DriveParams, thermal_time_constant),
        offset_of!(DriveParams, standstill_derating),
        offset_of!(DriveParams, standstill_speed),
        offset_of!(DriveParams, velocity_limit),
        offset_of!(DriveParams, computation_delay),
    ];
    for (i, offset) in p.iter().enumerate() {
        assert_eq!(params + offset, 8 + 8 * i, "parameter {i}");
    }
    assert_eq!(core::mem::size_of::<CrDriveParams>(), 112);
    assert_eq!(offset_of!(DriveInputs, damping_enabled), 24);
    assert_eq!(core::mem::size_of::<DriveInputs>(), 32);
    assert_eq!(offset_of!(DriveOutputs, force_set_ramped), 32);
    assert_eq!(offset_of!(DriveOutputs, limited), 40);
    assert_eq!(offset_of!(DriveOutputs, in_force), 41);
    assert_eq!(offset_of!(DriveOutputs, error), 42);
    assert_eq!(offset_of!(DriveOutputs, error_code), 43);
    assert_eq!(core::mem::size_of::<DriveOutputs>(), 48);
}

#[test]
fn every_parameter_outside_its_range_is_refused_by_name() {
    type Set = fn(&mut DriveParams, f64);
    let cases: [(Set, &[f64], ParamError); 12] = [
        (
            |p, v| p.sample_time = v,
            &[0.0, -T, f64::INFINITY, 1e-320],
            ParamError::SampleTime,
        ),
        (
            |p, v| p.encoder_resolution = v,
            &[-1e-6, f64::INFINITY],
            ParamError::EncoderResolution,
        ),
        (
            |p, v| p.speed_filter_time_constant = v,
            &[-1.0, f64::INFINITY],
            ParamError::SpeedFilterTimeConstant,
        ),
        (
            |p, v| p.suppression_time_constant = v,
            &[-1.0, f64::INFINITY],
            ParamError::SuppressionTimeConstant,
        ),
        (
            |p, v| p.integral_time = v,
            &[-1.0, f64::INFINITY, 5e-324],
            ParamError::IntegralTime,
        ),
        (
            |p, v| p.force_ramp = v,
            &[0.0, -1.0, f64::NEG_INFINITY],
            ParamError::ForceRamp,
        ),
        (|p, v| p.peak_force = v, &[0.0, -1.0], ParamError::PeakForce),
        (
            |p, v| p.continuous_force = v,
            &[0.0, -1.0],
            ParamError::ContinuousForce,
        ),
        (
            |p, v| p.thermal_time_constant = v,
            &[0.0, -1.0],
            ParamError::ThermalTimeConstant,
        ),
        (
            |p, v| p.standstill_derating = v,
            &[0.0, 1.5, f64::INFINITY],
            ParamError::StandstillDerating,
        ),
        (
            |p, v| p.standstill_speed = v,
            &[-1.0, f64::INFINITY],
            ParamError::StandstillSpeed,
        ),
        (
            |p, v| p.velocity_limit = v,
            &[0.0, -1.0],
            ParamError::VelocityLimit,
        ),
    ];
    let good = DriveParams::ideal(T);
    for (set, values, error) in cases {
        for &v in values.iter().chain(&[f64::NAN]) {
            let mut p = good;
            set(&mut p, v);
            assert_eq!(
                DriveController::new(p),
                Err(error),
                "{} = {v}",
                error.name()
            );
            let mut c = DriveController::new(good).unwrap();
            assert_eq!(c.set_params(p), Err(error));
            assert_eq!(*c.params(), good, "old parameters kept");
            let mut storage = core::mem::MaybeUninit::<DriveController>::uninit();
            let code =
                unsafe { ffi::cr_drive_init(storage.as_mut_ptr(), &ffi::CrDriveParams::new(p)) };
            assert_eq!(code, error.code());
        }
    }
    let mut p = good;
    p.computation_delay = 2;
    assert_eq!(DriveController::new(p), Err(ParamError::ComputationDelay));
    assert_eq!(ParamError::ComputationDelay.value(&p), 2.0);
}

#[test]
fn set_params_lowering_the_peak_force_limits_the_delayed_command() {
    let mut p = DriveParams::ideal(T);
    p.computation_delay = 1;
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 3000.0);
    c.step(&inputs(0.0, 3000.0, 0.0));
    p.peak_force = 1000.0;
    c.set_params(p).unwrap();
    let out = c.step(&inputs(0.0, 3000.0, 0.0));
    assert_eq!(out.force_command, 1000.0);
}

#[test]
fn older_params_struct_takes_ideal_values_for_the_missing_tail() {
    let mut p = DriveParams::ideal(T);
    p.computation_delay = 1;
    let mut cp = ffi::CrDriveParams::new(p);
    cp.struct_size = core::mem::offset_of!(ffi::CrDriveParams, params.computation_delay) as u32;
    let mut storage = core::mem::MaybeUninit::<DriveController>::uninit();
    unsafe {
        assert_eq!(ffi::cr_drive_init(storage.as_mut_ptr(), &cp), ffi::CR_OK);
        assert_eq!(storage.assume_init_ref().params().computation_delay, 0);
        for size in [0, 8, 12, 20, 113, 120] {
            cp.struct_size = size;
            assert_eq!(
                ffi::cr_drive_init(storage.as_mut_ptr(), &cp),
                ffi::CR_ERR_STRUCT_SIZE,
                "{size}"
            );
        }
    }
}

#[test]
fn error_reason_names_the_cause() {
    let mut p = DriveParams::ideal(T);
    p.velocity_limit = 0.5;
    let cases = [
        (inputs(1.0 * T, 0.0, 0.0), ErrorReason::VelocityLimit),
        (
            inputs(f64::INFINITY, 0.0, 0.0),
            ErrorReason::NonFinitePosition,
        ),
        (
            inputs(0.0, f64::NEG_INFINITY, 0.0),
            ErrorReason::NonFiniteSetPoint,
        ),
        (inputs(0.0, 0.0, -1.0), ErrorReason::InvalidDampingConstant),
        (
            inputs(0.0, 0.0, f64::NAN),
            ErrorReason::InvalidDampingConstant,
        ),
    ];
    for (input, reason) in cases {
        let mut c = started(p);
        let out = c.step(&input);
        assert_eq!((out.error, out.error_code), (1, reason as u8), "{reason:?}");
        assert_eq!(c.error_reason(), reason);
        c.acknowledge();
        assert_eq!(c.error_reason(), ErrorReason::None);
    }
}

#[test]
fn huge_finite_inputs_trip_instead_of_overflowing() {
    // A position jump of 2e308 m overflows the speed.
    let mut c = DriveController::new(DriveParams::ideal(T)).unwrap();
    c.reset(1e308, 0.0, 0.0);
    let out = c.step(&inputs(-1e308, 0.0, 0.0));
    assert_eq!(out.error_code, ErrorReason::NonFiniteSpeed as u8);
    assert!(out.speed_act.is_finite() && out.diff_speed.is_finite());
    // B_L·v beyond f64 with no force limit.
    let mut c = started(DriveParams::ideal(T));
    let out = c.step(&inputs(1e10 * T, 0.0, 1e300));
    assert_eq!(out.error_code, ErrorReason::NonFiniteForce as u8);
    assert_eq!(out.force_command, 0.0);
    assert_eq!(out.damping_force, 0.0);
    // A huge reset force is held within the peak force, also through the delay.
    let mut p = DriveParams::ideal(T);
    p.peak_force = 1000.0;
    p.computation_delay = 1;
    p.continuous_force = 500.0;
    let mut c = DriveController::new(p).unwrap();
    c.reset(0.0, 0.0, 1e300);
    for _ in 0..10 {
        let out = c.step(&inputs(0.0, 1e300, 0.0));
        assert!(out.force_command.abs() <= 1000.0, "{}", out.force_command);
    }
}

/// xorshift64*: a seeded generator, so a failing case reproduces.
pub(crate) struct Rng(pub(crate) u64);
impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(2685821657736338717)
    }
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Mostly plausible around `typical`, often pathological.
    fn value(&mut self, typical: f64) -> f64 {
        const SPECIAL: [f64; 10] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            0.0,
            1e300,
            -1e300,
            5e-324,
            1.0,
            f64::MAX,
        ];
        if self.uniform() < 0.15 {
            SPECIAL[(self.next() % SPECIAL.len() as u64) as usize]
        } else {
            typical * libm::pow(10.0, 6.0 * self.uniform() - 3.0)
        }
    }
    fn params(&mut self) -> DriveParams {
        let mut p = DriveParams::ideal(if self.uniform() < 0.9 {
            T
        } else {
            self.value(T)
        });
        p.encoder_resolution = if self.uniform() < 0.3 {
            self.value(1e-6)
        } else {
            0.0
        };
        p.speed_filter_time_constant = if self.uniform() < 0.3 {
            self.value(1e-3)
        } else {
            0.0
        };
        p.suppression_time_constant = if self.uniform() < 0.3 {
            self.value(1.0)
        } else {
            0.0
        };
        p.integral_time = if self.uniform() < 0.4 {
            self.value(0.01)
        } else {
            0.0
        };
        if self.uniform() < 0.5 {
            p.force_ramp = self.value(1e4);
        }
        if self.uniform() < 0.7 {
            p.peak_force = self.value(2000.0);
        }
        if self.uniform() < 0.4 {
            p.continuous_force = self.value(1000.0);
        }
        if self.uniform() < 0.3 {
            p.standstill_derating = self.uniform();
            p.standstill_speed = self.value(0.01);
        }
        if self.uniform() < 0.3 {
            p.velocity_limit = self.value(0.5);
        }
        p.computation_delay = (self.uniform() < 0.3) as u8;
        p
    }
}

#[test]
fn random_parameters_and_inputs_give_finite_commands_within_the_peak_force() {
    let mut rng = Rng(0x2545F4914F6CDD1D);
    let (mut accepted, mut limited, mut tripped) = (0, 0, 0);
    for _ in 0..3000 {
        let Ok(mut c) = DriveController::new(rng.params()) else {
            continue;
        };
        accepted += 1;
        c.reset(rng.value(0.01), rng.value(1e-3), rng.value(1000.0));
        let (mut x, mut force_set, mut b) = (0.0, rng.value(1000.0), rng.value(1e4));
        for _ in 0..300 {
            x += 1e-4 * (rng.uniform() - 0.5);
            if rng.uniform() < 0.02 {
                force_set = rng.value(1000.0);
            }
            if rng.uniform() < 0.02 {
                b = rng.value(1e4);
            }
            let input = DriveInputs {
                position: if rng.uniform() < 0.01 {
                    rng.value(1.0)
                } else {
                    x
                },
                force_set,
                damping_constant: b,
                damping_enabled: (rng.uniform() < 0.9) as u8,
            };
            let out = c.step(&input);
            let peak = c.params().peak_force;
            assert!(out.force_command.is_finite() && out.force_command.abs() <= peak);
            for v in [
                out.speed_act,
                out.diff_speed,
                out.damping_force,
                out.force_set_ramped,
            ] {
                assert!(v.is_finite(), "{out:?}");
            }
            let bad = !(input.position.is_finite()
                && input.force_set.is_finite()
                && input.damping_constant >= 0.0
                && input.damping_constant.is_finite());
            assert!(!bad || out.error == 1, "{input:?} → {out:?}");
            assert_eq!(out.error == 0, out.error_code == 0);
            if out.error != 0 {
                assert_eq!(out.force_command, 0.0);
                tripped += 1;
            }
            limited += out.limited as usize;
            if rng.uniform() < 0.03 {
                c.acknowledge();
            }
            if rng.uniform() < 0.005 {
                let old = *c.params();
                let new = rng.params();
                match c.set_params(new) {
                    Ok(()) => assert_eq!(*c.params(), new),
                    Err(_) => assert_eq!(*c.params(), old),
                }
            }
        }
    }
    // The generator reaches every branch: valid and refused sets, limits and trips.
    assert!(accepted > 1000 && accepted < 3000, "{accepted}");
    assert!(limited > 1000 && tripped > 1000, "{limited} {tripped}");
}

#[test]
fn integral_part_never_exceeds_the_force_limit() {
    let mut rng = Rng(7);
    for _ in 0..200 {
        let mut p = DriveParams::ideal(T);
        p.integral_time = 1e-3 * libm::pow(10.0, 2.0 * rng.uniform());
        p.peak_force = 500.0 + 2000.0 * rng.uniform();
        let mut c = started(p);
        let mut x = 0.0;
        let force_set = 3000.0 * (rng.uniform() - 0.5);
        for _ in 0..2000 {
            x += 0.2 * T * (rng.uniform() - 0.45);
            let out = c.step(&inputs(x, force_set, 1e4));
            let integral = out.damping_force - 1e4 * out.diff_speed;
            assert!(integral.abs() <= p.peak_force * (1.0 + 1e-12), "{integral}");
        }
    }
}
