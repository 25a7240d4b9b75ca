//! The conventional feeding drives in the whole winder (issue 12): dispatch to RK4, the
//! regulator's first-order law, the spindle's static force, chamber pressures, the play.

use contactroll_dynamics::drive::cylinder::AMBIENT;
use contactroll_dynamics::drive::{DA, DS, XD};
use contactroll_dynamics::lumped::XS;
use contactroll_dynamics::recorder::COLUMNS;
use contactroll_dynamics::{Config, Simulation};

/// The JSON of a small frozen winder pressing 3 kN with two drives from t = 10 s to `end`;
/// `drive` and `extra` spliced into the drive table and the top level.
fn json(drive: &str, extra: &str, end: f64) -> String {
    format!(
        r#"{{
        "time": {{"start": 10.0, "end": {end}, "sample_time": 125e-6, "substeps": 4}},
        "winding": {{"frozen": true, "core_radius": 0.15, "film_thickness": 14.8e-6,
                     "speed": 8.33, "width": 10.0, "film_density": 1390.0}},
        "nip": {{"radius": [0.15], "stiffness": [8e6], "damping": [5e3]}},
        "plant": {{"mill_roll_mass": 8000.0, "contact_roll_mass": 1200.0,
                   "slider_mass": 600.0, "frame_mass": 4000.0,
                   "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 2e4,
                   "slider_stiffness": 5e8, "slider_damping": 4e4,
                   "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                   "contact_roll_radius": 0.15}},
        "drive": {{"force_set": 3000.0, "damping_constant": 5000.0 {drive}}}
        {extra}
    }}"#
    )
}

fn config(drive: &str, extra: &str, end: f64) -> Config {
    Config::from_json(&json(drive, extra, end)).unwrap()
}

fn run(c: &Config) -> Simulation {
    let mut sim = Simulation::new(c).unwrap();
    sim.run(|_| true).unwrap();
    sim
}

fn column<'a>(sim: &'a Simulation, name: &str) -> &'a [f64] {
    let i = COLUMNS.iter().position(|c| *c == name).unwrap();
    &sim.recorder.data[i]
}

const SINE: &str = r#", "excitation": [{"kind": "sine", "target": "contact_roll",
                       "amplitude": 1000.0, "frequency": 10.0}]"#;

#[test]
fn only_the_linear_motor_is_stepped_exactly_every_conventional_drive_by_rk4() {
    let linear = run(&config("", SINE, 10.2));
    assert!(linear.plant.drive.exact_steppable());
    assert!(linear.exact.exact_samples > 1000, "linear motor exact");
    for kind in ["pneumatic", "hydraulic", "spindle_spring"] {
        let place = if kind == "spindle_spring" {
            "spindle_nut"
        } else {
            "drive_slider"
        };
        let sim = run(&config(
            &format!(r#", "type": "{kind}", "backlash_place": "{place}", "bore": 0.05"#),
            SINE,
            10.2,
        ));
        assert!(!sim.plant.drive.exact_steppable(), "{kind}");
        assert_eq!(
            sim.exact.exact_samples, 0,
            "{kind} went to the exact stepper"
        );
        // Pressing as set, in equilibrium from the start.
        let f_nip = column(&sim, "f_nip");
        assert!((f_nip[0] - 3000.0).abs() < 1.0, "{kind}: {}", f_nip[0]);
    }
}

#[test]
fn the_regulator_step_response_follows_its_first_order_law() {
    let tau = 0.05;
    let c = config(
        &format!(r#", "type": "pneumatic", "regulator_time_constant": {tau}"#),
        r#", "schedule": [{"time": 10.1, "force_set": 4000.0}]"#,
        10.4,
    );
    let mut sim = Simulation::new(&c).unwrap();
    let cyl = match sim.plant.drive.conventional.as_ref().unwrap().actuator {
        contactroll_dynamics::drive::Actuator::Pneumatic(c) => c,
        _ => unreachable!(),
    };
    let (p0, p1) = (cyl.pressure_for(1500.0), cyl.pressure_for(2000.0));
    let mut worst = 0.0f64;
    while sim.sample < sim.n_samples {
        sim.step_sample().unwrap();
        let t = sim.t - 10.1;
        // The step acts from the sample at 10.1 s on; the source is the state DS.
        let law = if t <= 1e-9 {
            p0
        } else {
            p1 + (p0 - p1) * (-t / tau).exp()
        };
        worst = worst.max((sim.state[DS] - law).abs());
    }
    assert!(
        worst < 1e-6 * (p1 - p0),
        "off the first-order law by {worst} Pa"
    );
    // The chamber follows and the nip presses with the new force.
    assert!((sim.state[DA] - p1).abs() < 0.01 * (p1 - AMBIENT));
}

#[test]
fn the_spindle_presses_with_spring_rate_times_compression_plus_prestress() {
    let (rate, prestress) = (2e5, 1000.0);
    let c = config(
        &format!(
            r#", "type": "spindle_spring", "backlash_place": "spindle_nut",
                "spring_rate": {rate}, "spring_prestress": {prestress}"#
        ),
        r#", "schedule": [{"time": 10.05, "force_set": 4000.0}],
             "record": {"every": 80}"#,
        // The package against the rolls is a lightly damped mode of about 1.7 Hz: settled
        // after some 20 s.
        35.0,
    );
    let sim = run(&c);
    let compression = sim.state[XS] - sim.state[XD];
    let package = 2.0 * (prestress + rate * compression);
    let f_nip = *column(&sim, "f_nip").last().unwrap();
    assert!(
        (f_nip - package).abs() < 2e-3 * package,
        "nip {f_nip} N vs 2 × (F0 + c·s) = {package} N"
    );
    // The spindle moved to the compression that presses with the new set point.
    assert!((f_nip - 4000.0).abs() < 0.01 * 4000.0, "{f_nip}");
    assert!(compression > 0.0);
}

#[test]
fn pneumatic_drives_output_their_chamber_pressures_which_show_a_wrong_air_stiffness() {
    let amplitude = |n: f64| {
        let sim = run(&config(
            &format!(
                r#", "type": "pneumatic", "polytropic_index": {n},
                    "regulator_conductance": 0.0, "bore": 0.063"#
            ),
            SINE,
            10.5,
        ));
        let p_a = column(&sim, "p_a");
        let f_nip = column(&sim, "f_nip");
        let tail = p_a.len() / 2;
        let ptp = |x: &[f64]| {
            x.iter().cloned().fold(f64::MIN, f64::max) - x.iter().cloned().fold(f64::MAX, f64::min)
        };
        (ptp(&p_a[tail..]), ptp(&f_nip[tail..]), p_a[0])
    };
    let (p_iso, f_iso, p0) = amplitude(1.0);
    let (p_adi, f_adi, _) = amplitude(1.4);
    let area = 0.25 * std::f64::consts::PI * 0.063f64.powi(2);
    assert!(
        (p0 - (AMBIENT + 1500.0 / area)).abs() < 1.0,
        "p_a = {p0} Pa"
    );
    assert!(p_iso > 0.0);
    // The pressure swing scales with n (for the same piston motion), the nip force barely.
    let pressure_ratio = p_adi / p_iso;
    let nip_ratio = f_adi / f_iso;
    assert!(pressure_ratio > 1.2, "pressures {pressure_ratio}");
    assert!((nip_ratio - 1.0).abs() < 0.1, "nip {nip_ratio}");
}

#[test]
fn zero_backlash_reproduces_the_backlash_free_drive_to_round_off() {
    for (kind, place) in [
        ("pneumatic", "drive_slider"),
        ("hydraulic", "roll_bearing"),
        ("spindle_spring", "spindle_nut"),
        ("spindle_spring", "drive_slider"),
    ] {
        let runs: Vec<Simulation> = [0.0, 1e-13]
            .iter()
            .map(|b| {
                run(&config(
                    &format!(
                        r#", "type": "{kind}", "backlash_place": "{place}", "backlash": {b},
                            "bore": 0.05"#
                    ),
                    SINE,
                    10.3,
                ))
            })
            .collect();
        let (a, b) = (column(&runs[0], "f_nip"), column(&runs[1], "f_nip"));
        let worst = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(worst < 1e-6 * 3000.0, "{kind}: {worst} N");
        assert!(column(&runs[1], "play_open").iter().all(|&o| o == 0.0));
    }
}

#[test]
fn a_play_at_the_roll_bearing_opens_under_the_rolls_inertia_and_one_at_the_drive_does_not() {
    // 2 kN at 10 Hz on the contact roll against a 3 kN pressing force: the bearing's link
    // force swings down to about 1 kN, no opening; at 4 kN it reverses and the play opens.
    // At the drive the slider's small acceleration never opens the preloaded link.
    let exc = |a: f64| {
        format!(
            r#", "excitation": [{{"kind": "sine", "target": "contact_roll",
                "amplitude": {a}, "frequency": 10.0}}]"#
        )
    };
    let play = r#", "type": "pneumatic", "backlash": 5e-4, "bore": 0.05"#;
    let bearing = run(&config(
        &format!(r#"{play}, "backlash_place": "roll_bearing""#),
        &exc(6000.0),
        10.5,
    ));
    let drive = run(&config(
        &format!(r#"{play}, "backlash_place": "drive_slider""#),
        &exc(6000.0),
        10.5,
    ));
    assert!(
        bearing.stats.play_open_time > 0.0,
        "the bearing's play opens"
    );
    assert_eq!(
        drive.stats.play_open_time, 0.0,
        "the drive's play stays closed"
    );
    let open = column(&bearing, "play_open");
    assert!(open.contains(&1.0));
}

#[test]
fn inconsistent_drive_parameters_are_refused_naming_the_field() {
    for (drive, field) in [
        (
            r#", "type": "pneumatic", "rod": 0.2, "bore": 0.1"#,
            "drive.rod",
        ),
        (
            r#", "type": "hydraulic", "dead_volume_a": -1e-5"#,
            "drive.dead_volume_a",
        ),
        (
            r#", "type": "pneumatic", "backlash": -1e-4"#,
            "drive.backlash",
        ),
        (
            r#", "type": "pneumatic", "backlash_place": "spindle_nut""#,
            "drive.backlash_place",
        ),
        (r#", "type": "gearbox""#, "drive.type"),
    ] {
        let err = Config::from_json(&json(drive, "", 11.0))
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{drive}: {err}");
    }
}
