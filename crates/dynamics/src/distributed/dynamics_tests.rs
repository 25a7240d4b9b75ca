//! Behaviour of the distributed model in time and of its reduction.

// Index loops read as the matrix equations they implement.
#![allow(clippy::needless_range_loop)]

use super::linalg::{solve_general, Square};
use super::plant::{dot, Plant};
use super::reduction::closed_stiffness;
use super::simulation::DistributedSimulation;
use super::tests::config;
use crate::config::{Config, ExcitationConfig, Target};
use crate::recorder::COLUMNS;
use crate::simulation::Simulation;

const WIDTH: f64 = 8.0;

/// Tubes of the test winder's masses (1200 kg contact roll, 8000 kg mill roll); `e` scales
/// Young's modulus.
pub(super) fn rolls(e: f64, extra: &str) -> String {
    let pi = core::f64::consts::PI;
    let contact_density = 1200.0 / WIDTH / (pi * (0.15f64.powi(2) - 0.12f64.powi(2)));
    let mill_density = 8000.0 / WIDTH / (pi * (0.2f64.powi(2) - 0.17f64.powi(2)));
    format!(
        r#""contact_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.15,
            "inner_radius": 0.12, "youngs_modulus": {}, "density": {contact_density}}}]}},
           "mill_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.2,
            "inner_radius": 0.17, "youngs_modulus": {}, "density": {mill_density}}}]}} {extra}"#,
        2.1e11 * e,
        2.1e11 * e
    )
}

fn with_excitation(mut c: Config, e: ExcitationConfig, end: f64) -> Config {
    c.excitation = vec![e];
    c.time.end = end;
    if let Some(d) = &mut c.distributed {
        if d.excitation_positions.len() > 1 {
            d.excitation_positions.truncate(1);
        }
    }
    c
}

fn sine(amplitude: f64, frequency: f64, start: f64) -> ExcitationConfig {
    ExcitationConfig::Sine {
        target: Target::ContactRoll,
        amplitude,
        frequency,
        phase: 0.0,
        start,
        stop: f64::INFINITY,
        fade_in: 0.0,
    }
}

fn impulse(start: f64) -> ExcitationConfig {
    ExcitationConfig::Impulse {
        target: Target::ContactRoll,
        impulse: 20.0,
        duration: Some(2e-3),
        start,
    }
}

fn column<'a>(data: &'a [Vec<f64>], name: &str) -> &'a [f64] {
    &data[COLUMNS.iter().position(|c| *c == name).unwrap()]
}

fn run(c: &Config) -> DistributedSimulation {
    let mut sim = DistributedSimulation::new(c).unwrap();
    sim.run(|_| true).unwrap();
    sim
}

#[test]
fn very_stiff_rolls_reproduce_the_lumped_delta_nip_force_and_drive_forces_within_1_percent() {
    let c = with_excitation(config(&rolls(1e4, "")), sine(1000.0, 10.0, 100.05), 100.4);
    let mut lumped_config = c.clone();
    lumped_config.model = "lumped".into();
    let mut lumped = Simulation::new(&lumped_config).unwrap();
    lumped.run(|_| true).unwrap();
    let dist = run(&c);
    assert!(dist.exact.exact_samples > dist.n_samples / 2);
    for name in ["delta", "f_nip", "f_mot", "x_cw", "x_w"] {
        let (a, b) = (
            column(&lumped.recorder.data, name),
            column(&dist.recorder.data, name),
        );
        assert_eq!(a.len(), b.len());
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(worst <= 0.01 * scale, "{name}: {worst:e} of {scale:e}");
    }
}

/// The contact roll's rocking: half the difference of its end displacements, from the node
/// data (m), its largest value after `from` rows.
fn rocking(sim: &DistributedSimulation, from: f64) -> Vec<f64> {
    let n = sim.plant.nodes;
    let rec = &sim.nodes;
    rec.t
        .iter()
        .enumerate()
        .filter(|(_, t)| **t >= from)
        .map(|(k, _)| 0.5 * (rec.contact_roll[k * n] - rec.contact_roll[k * n + n - 1]))
        .collect()
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn an_excitation_off_the_middle_excites_the_rocking_mode_and_rocking_damping_damps_it() {
    let at = |y: f64, extra: &str| {
        let mut c = with_excitation(config(&rolls(1.0, extra)), impulse(100.02), 100.6);
        c.distributed.as_mut().unwrap().excitation_positions = vec![y];
        c
    };
    let middle = run(&at(WIDTH / 2.0, ""));
    let off = run(&at(0.15 * WIDTH, ""));
    let (r_mid, r_off) = (
        peak(&rocking(&middle, 100.02)),
        peak(&rocking(&off, 100.02)),
    );
    assert!(r_off > 1e-7, "rocking {r_off:e} m");
    assert!(r_mid < 1e-3 * r_off, "centred {r_mid:e} vs off {r_off:e}");
    // Independent drives damp the rocking like coupled ones with rocking damping = B_L;
    // coupled with four times that damps it faster.
    let coupled = run(&at(
        0.15 * WIDTH,
        r#", "drives": "coupled", "rocking_damping": 20000.0"#,
    ));
    let late = |s: &DistributedSimulation| peak(&rocking(s, 100.35));
    assert!(
        late(&coupled) < 0.7 * late(&off),
        "coupled {:e} vs independent {:e}",
        late(&coupled),
        late(&off)
    );
}

/// Complex amplitude (re, im) of the displacement under a unit harmonic load `f` at ω for
/// M·ü + C·u̇ + K·u = f·e^{iωt}: [[K − ω²M, −ωC], [ωC, K − ω²M]]·[re; im] = [f; 0].
fn harmonic(k: &Square, c: &Square, m: &Square, f: &[f64], omega: f64) -> Vec<f64> {
    let n = k.n;
    let mut a = Square::zeros(2 * n);
    for i in 0..n {
        for j in 0..n {
            let d = k.at(i, j) - omega * omega * m.at(i, j);
            let w = omega * c.at(i, j);
            a.a[i * 2 * n + j] = d;
            a.a[i * 2 * n + n + j] = -w;
            a.a[(n + i) * 2 * n + j] = w;
            a.a[(n + i) * 2 * n + n + j] = d;
        }
    }
    let mut b = f.to_vec();
    b.extend(vec![0.0; n]);
    solve_general(&a, &b).unwrap()
}

#[test]
fn the_reduction_agrees_with_the_full_fe_model_over_the_bandwidth_kept() {
    // The closed winder's response to a force off the middle of the contact roll, 2 to
    // 200 Hz: the contact roll's ends and middle, reduced against full FE within 2 % of the
    // largest response at that frequency (the tolerance docs/distributed.md states).
    let mut c = with_excitation(config(&rolls(1.0, "")), sine(1.0, 10.0, 0.0), 101.0);
    c.distributed.as_mut().unwrap().excitation_positions = vec![0.3 * WIDTH];
    let plant = Plant::new(&c, 3000.0).unwrap();
    let w = &plant.winder;
    let kc = closed_stiffness(w, 0.0);
    let mut cc = w.c.clone();
    for i in 0..w.nodes {
        cc.add_spring(&w.gap_weights(i), w.node_damping(i));
    }
    let mut f = vec![0.0; w.dofs];
    for (j, v) in w.contact_roll.point(w.contact_at, 0.3 * WIDTH) {
        f[j] += v;
    }
    let r = plant.r;
    let reduce = |a: &Square| {
        let mut out = Square::zeros(r);
        let av: Vec<Vec<f64>> = plant.red.vectors.iter().map(|v| a.mul_vec(v)).collect();
        for i in 0..r {
            for j in 0..r {
                out.a[i * r + j] = dot(&plant.red.vectors[i], &av[j]);
            }
        }
        out
    };
    let (kr, cr, mr) = (reduce(&kc), reduce(&cc), reduce(&w.m));
    let fr: Vec<f64> = plant.red.vectors.iter().map(|v| dot(v, &f)).collect();
    let probes = [0, w.nodes / 2, w.nodes - 1].map(|i| w.contact_node(i));
    for hz in [2.0, 8.0, 13.0, 30.0, 60.0, 120.0, 200.0] {
        let omega = 2.0 * core::f64::consts::PI * hz;
        let full = harmonic(&kc, &cc, &w.m, &f, omega);
        let red = harmonic(&kr, &cr, &mr, &fr, omega);
        let expand = |x: &[f64], dof: usize| {
            let row = plant.red.row(dof);
            (dot(&row, &x[..r]), dot(&row, &x[r..]))
        };
        let magnitude = |re: f64, im: f64| (re * re + im * im).sqrt();
        let scale = probes
            .iter()
            .map(|&d| magnitude(full[d], full[w.dofs + d]))
            .fold(0.0, f64::max);
        for &d in &probes {
            let (re, im) = expand(&red, d);
            let err = magnitude(re - full[d], im - full[w.dofs + d]);
            assert!(
                err <= 0.02 * scale,
                "{hz} Hz, dof {d}: {err:e} of {scale:e}"
            );
        }
    }
}

#[test]
fn exact_stepping_equals_a_converged_rk4_run_while_the_line_stays_closed() {
    // Flexible rolls, the sine off the middle (in-phase and rocking modes), growing roll.
    let mut c = with_excitation(config(&rolls(1.0, "")), sine(500.0, 10.0, 100.02), 100.15);
    c.winding.frozen = false;
    c.distributed.as_mut().unwrap().excitation_positions = vec![0.3 * WIDTH];
    let exact = run(&c);
    // All but the sample in which the sine switches on (RK4 takes that one).
    assert_eq!(exact.exact.exact_samples, exact.n_samples - 1);
    let mut rk = c.clone();
    rk.time.stepper = "rk4".into();
    rk.time.substeps = 16;
    let reference = run(&rk);
    assert_eq!(reference.exact.exact_samples, 0);
    for name in ["x_cw", "delta", "f_nip"] {
        // The sine carried exactly (held linear over a sample it left 3e-6); the 4.0e-9 to
        // 4.9e-9 here are mostly the 16-substep reference's own (1.2e-9 to 1.4e-9 against 64).
        let d = deviation(&exact, &reference, name);
        assert!(d <= 1e-8, "{name}: {d:e} of the peak-to-peak");
    }
}

#[test]
fn a_run_without_excitation_stays_at_its_static_equilibrium() {
    // Frozen winding, pressing from the start: the reduced start is the equilibrium, for a
    // plain tube with independent drives and for a shell on a shaft with coupled drives.
    let shell = format!(
        r#""contact_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.15,
            "inner_radius": 0.14, "youngs_modulus": 2.1e12}}]}},
           "mill_roll": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.2,
            "inner_radius": 0.17, "youngs_modulus": 2.1e12}}]}},
           "shaft": {{"segments": [{{"start": 0, "end": {WIDTH}, "outer_radius": 0.1,
            "youngs_modulus": 2.1e12}}], "bearings": [1.8, 6.2], "bearing_stiffness": 1e9}},
           "drives": "coupled", "rocking_damping": 1e4, "rocking_stiffness": 1e6"#
    );
    for rolls_json in [rolls(1.0, ""), shell] {
        let mut c = config(&rolls_json);
        c.time.end = 100.05;
        let sim = run(&c);
        for name in ["x_cw", "x_w", "x_s", "f_nip"] {
            let x = column(&sim.recorder.data, name);
            let drift = x.iter().fold(0.0f64, |m, v| m.max((v - x[0]).abs()));
            // Round-off of the static solve (bearings 1e3x the film per node): 1e-5 of the
            // deflections (about 0.1 mm) and of the force; a start off the equilibrium
            // oscillates by its whole offset.
            let scale = if name == "f_nip" { 3000.0 } else { 1e-4 };
            assert!(drift < 1e-5 * scale, "{name}: drift {drift:e}");
        }
        assert_eq!(sim.exact.exact_samples, sim.n_samples);
    }
}

fn surface_sine(amplitude: f64) -> ExcitationConfig {
    ExcitationConfig::Sine {
        target: Target::Surface,
        amplitude,
        frequency: 10.0,
        phase: 0.0,
        start: 100.02,
        stop: f64::INFINITY,
        fade_in: 0.0,
    }
}

#[test]
fn a_surface_excitation_on_a_band_of_the_whole_width_is_the_uniform_one_and_off_centre_rocks() {
    let base = with_excitation(config(&rolls(1.0, "")), surface_sine(2e-5), 100.3);
    let banded = |y: f64, width: f64| {
        let mut c = base.clone();
        let d = c.distributed.as_mut().unwrap();
        d.excitation_positions = vec![y];
        d.excitation_widths = vec![width];
        run(&c)
    };
    let uniform = run(&base);
    let whole = banded(WIDTH / 2.0, WIDTH);
    let (a, b) = (
        column(&uniform.recorder.data, "delta"),
        column(&whole.recorder.data, "delta"),
    );
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(worst <= 1e-9 * scale, "{worst:e} of {scale:e}");
    // A 1 m band near the drive side: the line load follows it, the roll rocks.
    let off = banded(0.85 * WIDTH, 1.0);
    let centred = banded(WIDTH / 2.0, 1.0);
    assert!(peak(&rocking(&off, 100.02)) > 100.0 * peak(&rocking(&centred, 100.02)));
    // All but the sample in which the sine switches on (RK4 takes that one).
    assert!(off.exact.exact_samples == off.n_samples - 1);
    // The exact transition's band inputs against RK4.
    let mut c = base.clone();
    let d = c.distributed.as_mut().unwrap();
    d.excitation_positions = vec![0.85 * WIDTH];
    d.excitation_widths = vec![1.0];
    c.time.stepper = "rk4".into();
    c.time.substeps = 8;
    let reference = run(&c);
    // The sine carried exactly (held linear over a sample it left a few 1e-5 of the swing
    // here); 8.4e-7 is the RK4 reference's, at 8 substeps (the sine's start split).
    let d = deviation(&off, &reference, "delta");
    assert!(d <= 2e-6, "exact vs RK4: {d:e} of the peak-to-peak");
}

/// Largest deviation of the recorded `name` of `a` from `reference`, relative to the
/// reference's peak-to-peak.
fn deviation(a: &DistributedSimulation, reference: &DistributedSimulation, name: &str) -> f64 {
    let (a, b) = (
        column(&a.recorder.data, name),
        column(&reference.recorder.data, name),
    );
    let span = b.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - b.iter().cloned().fold(f64::INFINITY, f64::min);
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    worst / span
}

#[test]
fn the_exact_step_carries_sines_exactly_against_a_converged_rk4_run() {
    // The 10 Hz sine of the whole surface between the 8 and 13 Hz modes (held linear over a
    // sample it left 2.6e-6 of the peak-to-peak here), and a force sine off the middle with a
    // multisine of two terms on the mill roll; growing roll. Exact: 5e-11 to 1.4e-10. The
    // sines act from before the run: a start jumps (the surface rate, the multisine's
    // value), and RK4 converges only at first order over a jump.
    let sine_from = |target: Target, amplitude: f64| ExcitationConfig::Sine {
        target,
        amplitude,
        frequency: 10.0,
        phase: 0.0,
        start: 99.0,
        stop: f64::INFINITY,
        fade_in: 0.0,
    };
    let multisine = ExcitationConfig::Multisine {
        target: Target::MillRoll,
        frequencies: vec![7.0, 31.0],
        amplitudes: vec![300.0, 200.0],
        phases: vec![0.3, 1.1],
        start: 99.0,
        stop: f64::INFINITY,
    };
    let cases = [
        vec![sine_from(Target::Surface, 2e-5)],
        vec![sine_from(Target::ContactRoll, 500.0), multisine],
    ];
    for excitations in cases {
        let mut c = config(&rolls(1.0, ""));
        c.time.end = 100.15;
        c.winding.frozen = false;
        let d = c.distributed.as_mut().unwrap();
        d.excitation_positions = vec![0.3 * WIDTH; excitations.len()];
        c.excitation = excitations;
        let exact = run(&c);
        assert_eq!(exact.exact.exact_samples, exact.n_samples);
        let mut rk = c.clone();
        rk.time.stepper = "rk4".into();
        rk.time.substeps = 32;
        let reference = run(&rk);
        for name in ["x_cw", "delta", "f_nip"] {
            let d = deviation(&exact, &reference, name);
            assert!(d <= 1e-9, "{name}: {d:e} of the peak-to-peak");
        }
    }
}

#[test]
fn a_rotating_dip_lifts_the_line_once_per_revolution_at_its_place_and_a_fixed_one_does_not() {
    // A 0.5 mm dip (deeper than the film's 0.375 mm penetration) over 1 m of the width at
    // y = 2 m; turning, over 5 cm of the circumference.
    let profile = |rotating: bool| {
        format!(
            r#", "profile": {{"rotating": {rotating}, "bump_height": -5e-4, "bump_position": 2.0,
                "bump_width": 1.0, "bump_arc_length": 0.05}}"#
        )
    };
    let setup = |rotating: bool, stepper: &str| {
        let mut c = config(&rolls(1.0, &profile(rotating)));
        c.time.end = 100.6;
        c.time.stepper = stepper.into();
        c
    };
    let turning = run(&setup(true, "auto"));
    let w = &turning.plant.winding;
    let period = 2.0 * core::f64::consts::PI * w.radius(100.0) / w.speed;
    let spacing = WIDTH / (turning.plant.nodes - 1) as f64;
    assert!(turning.events.len() >= 4, "{} events", turning.events.len());
    for (k, (ev, y)) in turning
        .events
        .iter()
        .zip(&turning.event_positions)
        .enumerate()
    {
        assert!((y - 2.0).abs() <= spacing, "event {k} at y = {y} m");
        if k > 0 {
            let dt = ev.t_start - turning.events[k - 1].t_start;
            assert!((dt - period).abs() < 1e-3 * period, "{dt} s vs {period} s");
        }
    }
    // The exact step between the passages, RK4 while the dip is in the nip: the events of
    // an RK4 run.
    assert!(turning.exact.exact_samples > turning.n_samples * 9 / 10);
    assert!(turning.exact.exact_samples < turning.n_samples);
    let rk4 = run(&setup(true, "rk4"));
    assert_eq!(rk4.events.len(), turning.events.len());
    for (a, b) in turning.events.iter().zip(&rk4.events) {
        assert!((a.t_start - b.t_start).abs() < 1e-5 && (a.t_end - b.t_end).abs() < 1e-5);
    }
    // Fixed, the dip opens the line there for good: a steady open stretch, no passages.
    let fixed = run(&setup(false, "auto"));
    assert!(fixed.events.is_empty());
    let open = &fixed.open_fraction;
    assert!(open[0] > 0.0 && open.iter().all(|f| (f - open[0]).abs() < 1e-12));
}

/// The closed line's eigenfrequencies (Hz, ascending) of the reduced plant at its last
/// refresh, and of the full FE winder of the same parameters (the winder at `t`, the film
/// springs and the wound mass of that refresh).
fn closed_line_frequencies(plant: &Plant, c: &Config, t: f64) -> (Vec<f64>, Vec<f64>) {
    use super::linalg::generalized_eigen;
    use super::model::Winder;
    let hz = |values: Vec<f64>| -> Vec<f64> {
        let mut f: Vec<f64> = values
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * core::f64::consts::PI))
            .collect();
        f.sort_by(f64::total_cmp);
        f
    };
    let r = plant.r;
    let mut k = plant.red.k.clone();
    for i in 0..plant.nodes {
        let g = &plant.gap[i * r..(i + 1) * r];
        for a in 0..r {
            for b in 0..r {
                k.a[a * r + b] += plant.node_stiffness[i] * g[a] * g[b];
            }
        }
    }
    let reduced = hz(generalized_eigen(&k, &plant.reduced_mass()).unwrap().0);
    let w = Winder::new(c, t).unwrap();
    let mut kc = w.k.clone();
    for i in 0..w.nodes {
        kc.add_spring(&w.gap_weights(i), plant.node_stiffness[i]);
    }
    // The mill roll's mass at the refresh's film mass instead of t's.
    let mut unit = w.mill_roll.clone();
    unit.mass_per_length.iter_mut().for_each(|m| *m = 1.0);
    let (mut k_dummy, mut m_unit) = (Square::zeros(w.dofs), Square::zeros(w.dofs));
    unit.assemble(w.mill_at, &mut k_dummy, &mut m_unit, 0.0);
    let change = plant.film_mass_at - plant.winding.film_mass(t) / w.width;
    let mut m = w.m.clone();
    m.a.iter_mut()
        .zip(&m_unit.a)
        .for_each(|(m, u)| *m += change * u);
    let full = hz(generalized_eigen(&kc, &m).unwrap().0);
    (reduced, full)
}

#[test]
fn over_a_winding_the_rebuilt_reduction_keeps_the_full_fe_frequencies_and_the_run_continuous() {
    // A fast winding (1 mm film at 20 m/s) from R = 0.15 m to 0.25 m in 6.3 s: the mill
    // roll's mass per length grows by 17 %, the film stiffness by 14 %; the closed-line mode
    // at 265 Hz at the start, above the 260 Hz cut-off, comes down to 244 Hz.
    let mut c = config(&rolls(
        1.0,
        r#", "nodes": 21, "cutoff_frequency": 260.0, "basis_tolerance": 0.1"#,
    ));
    c.winding.frozen = false;
    c.winding.film_thickness = 1e-3;
    c.winding.speed = 20.0;
    c.nip.radius = vec![0.15, 0.5];
    c.nip.stiffness = vec![8e6, 1.2e7];
    c.nip.damping = vec![5e3, 6e3];
    c.time.start = 0.0;
    c.time.sample_time = 2e-3;
    let end = (0.0625 - 0.0225) * core::f64::consts::PI / (1e-3 * 20.0);
    c.time.end = (end / 2e-3).round() * 2e-3;
    let mut sim = DistributedSimulation::new(&c).unwrap();
    sim.run(|_| true).unwrap();
    let d = c.distributed.as_ref().unwrap();
    assert!(!sim.rebuilds.is_empty());
    // The physical state carried across: what the new basis misses of it.
    for r in &sim.rebuilds {
        assert!(r.displacement_error < 1e-10, "{r:?}");
        assert!(r.velocity_error < 1e-6, "{r:?}");
    }
    // Every closed-line mode of the full FE model up to 1/√(1 + tolerance) of the cut-off (a
    // mode may have come below the cut-off since the last rebuild, by at most that factor
    // for a mass change) is the reduced model's within 1e-6; the basis of the start misses
    // the mode that came down.
    let kept = |plant: &Plant| {
        let (reduced, full) = closed_line_frequencies(plant, &c, c.time.end);
        full.iter()
            .zip(&reduced)
            .take_while(|(f, _)| **f < d.cutoff_frequency / (1.0 + d.basis_tolerance).sqrt())
            .map(|(f, g)| ((g - f) / f).abs())
            .fold(0.0, f64::max)
    };
    assert!(kept(&sim.plant) < 1e-6, "rebuilt: {:e}", kept(&sim.plant));
    let mut stale = Plant::new(&c, c.drive.force_set).unwrap();
    stale.on_sample(c.time.end, sim.n_samples);
    assert!(kept(&stale) > 1e-2, "the start's basis: {:e}", kept(&stale));
    // Continuous across the rebuilds: the second difference of delta, the nip force and the
    // contact roll there no larger than elsewhere in the run (after the first 0.1 s).
    let t = column(&sim.recorder.data, "t");
    let at_rebuild = |k: usize| {
        sim.rebuilds
            .iter()
            .any(|r| (r.time - t[k]).abs() < 1e-9 || (r.time - t[k - 1]).abs() < 1e-9)
    };
    for name in ["delta", "f_nip", "x_cw"] {
        let x = column(&sim.recorder.data, name);
        let (mut there, mut elsewhere) = (0.0f64, 0.0f64);
        for k in 100..x.len() {
            let second = (x[k] - 2.0 * x[k - 1] + x[k - 2]).abs();
            if at_rebuild(k) {
                there = there.max(second);
            } else {
                elsewhere = elsewhere.max(second);
            }
        }
        assert!(
            there > 0.0 && there <= elsewhere,
            "{name}: {there:e} vs {elsewhere:e}"
        );
    }
}

/// The test winder on 11 nodes with `excitations` (JSON each) from 100 s to 100.06 s.
fn jumping_config(excitations: &[&str]) -> Config {
    let mut c = config(&rolls(1.0, r#", "nodes": 11"#));
    c.excitation = excitations
        .iter()
        .map(|e| serde_json::from_str(e).unwrap())
        .collect();
    c.time.end = 100.06;
    c
}

/// `jumping_config` with one `excitation`, run by RK4 at `substeps`.
fn jumping(excitation: &str, substeps: usize) -> DistributedSimulation {
    let mut c = jumping_config(&[excitation]);
    (c.time.substeps, c.time.stepper) = (substeps, "rk4".into());
    run(&c)
}

/// A 500 N step on the contact roll switching 60 µs into a sample (in its second substep),
/// a 300 N rectangle at 150 Hz (duty 0.37) switching anywhere in substeps, and a 20 µm
/// surface step (every node's gap jumps). RK4 at 4 substeps against 64 (converged: 1e-10 of
/// x_cw's range from 256; both split at the same jumps), deviations of x_cw, delta, f_nip
/// over the reference's range. Integrated across the jumps they were first order in them:
/// (2.0e-4, 2.2e-4, 1.9e-4), (2.2e-3, 2.2e-3, 2.3e-3), (2.0e-4, 1.9e-4, 1.7e-4). Split, what
/// is left is RK4's own error at 4 substeps of this stiff plant (its top modes near the
/// stability limit): (2.8e-6, 4.1e-6, 2.0e-5), (2.8e-5, 3.3e-5, 1.3e-4), (8.9e-7, 1.1e-6,
/// 2.6e-5); the step on a sample instant leaves 2.75e-6 of x_cw too. The nip force carries
/// the top modes most: its limit is 5 times the others'.
#[test]
fn an_excitation_jump_inside_a_substep_is_stepped_to_rk4_accuracy() {
    let cases = [
        (
            r#"{"kind": "step", "target": "contact_roll", "amplitude": 500.0,
                "start": 100.02006}"#,
            1e-5,
        ),
        (
            r#"{"kind": "rectangle", "target": "contact_roll", "amplitude": 300.0,
                "frequency": 150.0, "duty": 0.37, "start": 100.01004}"#,
            1e-4,
        ),
        (
            r#"{"kind": "step", "target": "surface", "amplitude": 2e-5, "start": 100.03003}"#,
            1e-5,
        ),
    ];
    for (excitation, limit) in cases {
        let (sim, reference) = (jumping(excitation, 4), jumping(excitation, 64));
        assert_eq!(sim.substeps, 4);
        for (name, limit) in [("x_cw", limit), ("delta", limit), ("f_nip", 5.0 * limit)] {
            let error = deviation(&sim, &reference, name);
            assert!(
                error <= limit,
                "{excitation}: {name} deviates by {error:.1e} of its range"
            );
        }
    }
}

/// A surface step deeper than the penetration (2 mm against 0.375 mm) for 1 ms opens the
/// whole line at the jump and closes it at the jump back: the bounce starts and ends there
/// (not where a line between the ends of the substep across each jump crosses the contact
/// level: up to a substep, 31 µs, off), and its deepest gap has a place on the line.
#[test]
fn a_surface_jump_that_opens_the_line_starts_and_ends_the_bounce_at_the_jumps() {
    let sim = jumping(
        r#"{"kind": "step", "target": "surface", "amplitude": -2e-3, "start": 100.03003,
            "stop": 100.03103}"#,
        4,
    );
    assert_eq!(sim.events.len(), 1, "{:?}", sim.events);
    let event = sim.events[0];
    assert!(
        (event.t_start - 100.03003).abs() < 1e-12,
        "{}",
        event.t_start
    );
    assert!((event.t_end - 100.03103).abs() < 1e-12, "{}", event.t_end);
    assert!(event.min_delta < -1e-3, "{}", event.min_delta);
    assert!(sim.event_positions[0].is_finite());
}

/// Bounces opened by 2 mm dips of the surface shorter than a substep report where along the
/// width the line opened: within the width for a dip over all of it, under the band for a
/// dip on a 1 m band at the drive side (the bounce's own position, not the last one's).
#[test]
fn a_bounce_from_a_surface_dip_has_the_position_where_the_line_opened() {
    let dip = |start: f64| {
        format!(
            r#"{{"kind": "step", "target": "surface", "amplitude": -2e-3, "start": {start},
                "stop": {}}}"#,
            start + 20e-6
        )
    };
    let mut c = jumping_config(&[&dip(100.02003), &dip(100.04003)]);
    let d = c.distributed.as_mut().unwrap();
    // The first dip over the whole width, the second on a 1 m band at the drive side.
    d.excitation_positions = vec![WIDTH / 2.0, 0.85 * WIDTH];
    d.excitation_widths = vec![0.0, 1.0];
    (c.time.substeps, c.time.stepper) = (4, "rk4".into());
    let sim = run(&c);
    assert_eq!(sim.events.len(), 2, "{:?}", sim.events);
    for (event, position) in sim.events.iter().zip(&sim.event_positions) {
        assert!(event.min_delta < -5e-4, "{event:?}");
        assert!(
            (0.0..=WIDTH).contains(position),
            "{event:?} at {position} m"
        );
    }
    // The band's dip opens the line under the band, not where the first one did.
    let second = sim.event_positions[1];
    assert!((second - 0.85 * WIDTH).abs() <= 0.5, "{second} m");
}

/// The exact step holds an excitation linear over a sample: a rectangle switching inside
/// one (300 N at 150 Hz, duty 0.37, the line closed throughout) was smeared over it, 3.4e-2
/// of x_cw's range off a converged RK4 run (64 substeps, split at the switchings). RK4 takes
/// the samples with a switching, the exact step the others (the rectangle's value constant
/// over them): 1.5e-6, 1.9e-6, 9.8e-6 of x_cw's, delta's and f_nip's range.
#[test]
fn the_exact_step_leaves_a_sample_with_a_rectangle_switching_to_rk4() {
    let excitation = r#"{"kind": "rectangle", "target": "contact_roll", "amplitude": 300.0,
        "frequency": 150.0, "duty": 0.37, "start": 100.01004}"#;
    let auto = run(&jumping_config(&[excitation]));
    // 15 switchings from the start to the end, a sample each: the exact step takes the rest.
    assert!(auto.exact.exact_samples >= auto.n_samples - 16);
    let reference = jumping(excitation, 64);
    for (name, limit) in [("x_cw", 1e-5), ("delta", 1e-5), ("f_nip", 5e-5)] {
        let error = deviation(&auto, &reference, name);
        assert!(
            error <= limit,
            "{name} deviates by {error:.1e} of its range"
        );
    }
}
