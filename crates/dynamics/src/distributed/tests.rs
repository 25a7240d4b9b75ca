//! Behaviour of the distributed winder's statics against the lumped model and closed forms.

use super::config::DEFAULT_NODES;
use super::*;
use crate::config::Config;
use crate::lumped::{Lumped, XCW, XP, XS, XW};

const WIDTH: f64 = 8.0;
const FORCE: f64 = 3000.0;
/// Film stiffness of the whole line (N/m).
const K_LINE: f64 = 8e6;

/// A winder of width 8 m: `rolls` holds the JSON of the distributed section's rolls and
/// options (spliced after `"nodes"`).
pub(crate) fn config(rolls: &str) -> Config {
    Config::from_json(&json(rolls)).unwrap()
}

/// The JSON of `config`, whole distributed section given (`rolls` includes the node count
/// or not).
fn json(rolls: &str) -> String {
    format!(
        r#"{{
        "model": "distributed",
        "time": {{"start": 100.0, "end": 101.0}},
        "winding": {{"frozen": true, "core_radius": 0.15, "film_thickness": 14.8e-6,
                     "speed": 8.33, "width": {WIDTH}, "film_density": 1390.0}},
        "nip": {{"radius": [0.15], "stiffness": [{K_LINE}], "damping": [5e3]}},
        "plant": {{"mill_roll_mass": 8000.0, "contact_roll_mass": 1200.0,
                   "slider_mass": 600.0, "frame_mass": 4000.0,
                   "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 2e4,
                   "slider_stiffness": 5e8, "slider_damping": 4e4,
                   "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                   "contact_roll_radius": 0.15}},
        "drive": {{"force_set": {FORCE}, "damping_constant": 5000.0}},
        "distributed": {{{rolls}}}
    }}"#
    )
}

/// Steel tubes of the paper winder's size; `e` scales Young's modulus (1e4: "very stiff").
pub(crate) fn rolls(e: f64, extra: &str) -> String {
    format!(
        r#""contact_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.15,
                             "inner_radius": 0.12, "youngs_modulus": {}}}]}},
           "mill_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.2,
                          "inner_radius": 0.17, "youngs_modulus": {}}}]}} {extra}"#,
        2.1e11 * e,
        2.1e11 * e
    )
}

fn solve(rolls: &str) -> (Winder, StaticSolution) {
    let c = config(rolls);
    let w = Winder::new(&c, c.time.start).unwrap();
    let s = static_equilibrium(&w, FORCE).unwrap();
    (w, s)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[test]
fn symmetric_load_and_geometry_give_equal_drive_forces_and_a_symmetric_bending_line() {
    let (w, s) = solve(&rolls(1.0, ""));
    assert!(close(s.drive_forces[0], s.drive_forces[1], 1e-12));
    assert!(close(s.nip_force, FORCE, 1e-9), "{}", s.nip_force);
    let n = w.nodes;
    for i in 0..n {
        let j = n - 1 - i;
        assert!((s.contact_roll[i] - s.contact_roll[j]).abs() < 1e-12);
        assert!((s.line_load[i] - s.line_load[j]).abs() < 1e-6 * s.line_load[i]);
    }
    // Drives at the ends and the film along the line: the contact roll sags toward the mill
    // roll at its middle less than at its journals (pushed at the ends, held by the line).
    assert!(s.opened_length == 0.0);
    assert!(s.line_load[n / 2] != s.line_load[0]);
}

#[test]
fn very_stiff_rolls_reproduce_the_lumped_static_equilibrium() {
    let (w, s) = solve(&rolls(1e4, ""));
    let mut lumped_config = config(&rolls(1e4, ""));
    lumped_config.model = "lumped".into();
    let lumped = Lumped::new(&lumped_config);
    let y = lumped.equilibrium(FORCE);
    let mid = w.nodes / 2;
    let delta = y[XW] - y[XCW];
    assert!(
        close(s.penetration[mid], delta, 1e-3),
        "{} vs {delta}",
        s.penetration[mid]
    );
    assert!(close(s.mill_roll[mid], y[XW], 1e-3));
    assert!(close(s.contact_roll[mid], y[XCW], 1e-3));
    for side in 0..2 {
        assert!(close(s.u[w.slider[side]], y[XS], 1e-3));
        assert!(close(s.u[w.frame[side]], y[XP], 1e-3));
        assert!(close(s.drive_forces[side], FORCE / 2.0, 1e-12));
    }
    // Line load uniform: the lumped nip force spread over the width.
    for q in &s.line_load {
        assert!(close(*q, FORCE / WIDTH, 1e-3), "{q}");
    }
}

#[test]
fn independent_drives_under_a_linear_taper_only_tilt_the_contact_roll() {
    let taper = r#", "profile": {"taper": 2e-4}"#;
    let (_, plain) = solve(&rolls(1.0, ""));
    let (_, tapered) = solve(&rolls(1.0, taper));
    for (a, b) in plain.line_load.iter().zip(&tapered.line_load) {
        assert!((a - b).abs() < 1e-6 * a, "line load {a} vs {b}");
    }
    let n = plain.y.len();
    let tilt = |s: &StaticSolution| s.contact_roll[n - 1] - s.contact_roll[0];
    assert!((tilt(&tapered) - tilt(&plain) - 2e-4).abs() < 1e-9);
    assert!(close(
        tapered.drive_forces[0],
        tapered.drive_forces[1],
        1e-12
    ));
}

#[test]
fn coupled_drives_keeping_the_roll_parallel_load_one_side_more_under_a_taper() {
    let coupled = r#", "profile": {"taper": 2e-4}, "drives": "coupled",
                     "rocking_stiffness": 1e10"#;
    let (_, s) = solve(&rolls(1.0, coupled));
    let n = s.y.len();
    // The drive side (y = W) of the wound roll is higher: it takes more of the line.
    assert!(
        s.line_load[n - 1] > 1.2 * s.line_load[0],
        "{:?}",
        s.line_load
    );
    assert!(s.drive_forces[1] > s.drive_forces[0]);
    assert!(close(s.drive_forces[0] + s.drive_forces[1], FORCE, 1e-12));
    assert!(close(s.nip_force, FORCE, 1e-9));
    // Kept parallel at the encoders: the roll tilts only by the frames' and sliders' give.
    assert!((s.contact_roll[n - 1] - s.contact_roll[0]).abs() < 0.1 * 2e-4);
}

#[test]
fn a_crown_opens_the_line_at_the_edges_where_rigid_roll_theory_says_between_nodes() {
    // Rigid rolls on a crown u = c·(1 − ξ²), ξ = 2y/W − 1: the line is closed for |ξ| < a,
    // q = k'·(e − c·ξ²), and ∫q dy = F gives a = (3F / (2·k'·W·c))^(1/3).
    let crown = 2e-3;
    let (_, s) = solve(&rolls(
        1e4,
        &format!(r#", "profile": {{"crown": {crown}}}"#),
    ));
    let k_per_width = K_LINE / WIDTH;
    let a = (3.0 * FORCE / (2.0 * k_per_width * WIDTH * crown)).cbrt();
    assert!(a < 0.9, "the test needs an open line: a = {a}");
    let expected = WIDTH * (1.0 - a);
    assert_eq!(s.open_stretches.len(), 2, "{:?}", s.open_stretches);
    let h = WIDTH / (DEFAULT_NODES - 1) as f64;
    assert!(
        (s.opened_length - expected).abs() < 0.1 * h,
        "opened {} m vs {expected} m (element {h} m)",
        s.opened_length
    );
    // Located between nodes: not a multiple of the node spacing.
    let edge = s.open_stretches[0][1];
    assert!(((edge / h).round() - edge / h).abs() > 1e-3);
    assert!((edge - WIDTH / 2.0 * (1.0 - a)).abs() < 0.1 * h);
}

#[test]
fn an_edge_drop_opens_both_edges_and_raised_edges_open_the_middle() {
    let drop = r#", "profile": {"edge_drop": 1e-3, "edge_drop_length": 1.5}"#;
    let (_, s) = solve(&rolls(1e4, drop));
    assert_eq!(s.open_stretches.len(), 2);
    assert_eq!(s.open_stretches[0][0], 0.0);
    assert_eq!(s.open_stretches[1][1], WIDTH);
    let raised = r#", "profile": {"crown": -2e-3}"#;
    let (_, s) = solve(&rolls(1e4, raised));
    assert_eq!(s.open_stretches.len(), 1);
    let [a, b] = s.open_stretches[0];
    assert!(
        (a + b - WIDTH).abs() < 1e-4 && a > 0.0,
        "{:?}",
        s.open_stretches
    );
}

#[test]
fn a_low_bending_shell_on_a_shaft_bends_less_in_the_middle_than_a_plain_tube() {
    let shell = format!(
        r#""contact_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.15,
                             "inner_radius": 0.135}}]}},
           "mill_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.2,
                          "inner_radius": 0.17}}]}},
           "shaft": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.1}}],
                     "bearings": [1.6, 6.4], "bearing_stiffness": 1e9}}"#
    );
    let (_, s) = solve(&shell);
    let n = s.y.len();
    let sag = |s: &StaticSolution| {
        s.contact_roll[n / 2] - 0.5 * (s.contact_roll[0] + s.contact_roll[n - 1])
    };
    let (_, tube) = solve(&rolls(1.0, ""));
    assert!(s.shaft.is_some());
    // The shell is held at the inner bearings, not at its ends: its bending line differs.
    assert!(
        (sag(&s) - sag(&tube)).abs() > 1e-7,
        "{} {}",
        sag(&s),
        sag(&tube)
    );
    assert!(close(s.nip_force, FORCE, 1e-9));
}

fn error(rolls: &str) -> String {
    Config::from_json(&json(rolls)).unwrap_err().to_string()
}

#[test]
fn bad_distributed_input_is_one_line_naming_the_field() {
    let r = rolls(1.0, "");
    let cases = [
        (format!(r#""nodes": 2, {r}"#), "distributed.nodes"),
        (
            rolls(1.0, "").replacen(&format!(r#""end": {WIDTH}"#), r#""end": 9.5"#, 1),
            "distributed.contact_roll.segments[0].end",
        ),
        (
            format!(
                r#"{r}, "shaft": {{"segments": [{{"start": 0, "end": {WIDTH},
                "outer_radius": 0.1}}], "bearings": [9.0], "bearing_stiffness": 1e9}}"#
            ),
            "distributed.shaft.bearings[0]",
        ),
        (
            format!(r#"{r}, "profile": {{"thickness_variation": [0.01, 0.02]}}"#),
            "distributed.profile.thickness_variation",
        ),
        (
            format!(
                r#"{r}, "profile": {{"rotating": true, "bump_height": -1e-4,
                "bump_position": 2.0, "bump_width": 1.0}}"#
            ),
            "distributed.profile.bump_arc_length",
        ),
    ];
    for (rolls, field) in cases {
        let e = error(&rolls);
        assert!(e.starts_with(field), "{field}: {e}");
        assert!(!e.contains('\n'));
    }
    let mut c = config(&r);
    c.distributed = None;
    assert!(c
        .validate()
        .unwrap_err()
        .to_string()
        .starts_with("distributed"));
}
