//! Feasibility of a split run (`crate::parallel`): does a simulation started W seconds before
//! a join instant from the scenario's initial condition there (`Simulation::starting_at`,
//! the global frame) reach the sequential run's state at the join, and do the two stay
//! together after it? `cargo run --release --example join_convergence -- CONFIG.json JOIN_S
//! W_S...` prints per W the largest difference of each plant state (absolute, and relative
//! to the sequential state's own size) and the join difference (`Simulation::
//! join_difference`: None where a discrete part differs) at the join and at 1, 10, 100 s
//! after it.
use contactroll_dynamics::lumped::N_STATE;
use contactroll_dynamics::{Config, Simulation};

const NAMES: [&str; N_STATE] = [
    "x_w", "x_cw", "x_s", "x_p", "v_w", "v_cw", "v_s", "v_p", "f_1", "f_2", "x_d", "v_d", "d_a",
    "d_b", "d_s",
];

fn report(label: &str, a: &Simulation, b: &Simulation) {
    let mut line = format!("{label:>12}:");
    let mut worst = (0.0f64, "");
    for (name, (x, y)) in NAMES.iter().zip(a.state.iter().zip(&b.state)).take(10) {
        let d = (x - y).abs();
        let rel = d / x.abs().max(1e-300);
        if rel > worst.0 {
            worst = (rel, name);
        }
        line += &format!(" {name}={d:.1e}");
    }
    let join = a.join_difference(b, f64::INFINITY);
    if std::env::var("DUMP").is_ok() {
        println!("{:?}\n{:?}", a.machine(0), b.machine(0));
    }
    println!(
        "{line}\n{:>12}  worst relative to its own size {:.2e} ({}), join difference {:?}, states {:?}/{:?}, events seq {} seg {}",
        "",
        worst.0,
        worst.1,
        join,
        a.drive_state(0),
        b.drive_state(0),
        a.events.len(),
        b.events.len()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let json = std::fs::read_to_string(&args[1]).expect("read config");
    let c = Config::from_json(&json).unwrap_or_else(|e| panic!("{e}"));
    let join: f64 = args[2].parse().unwrap();
    let ws: Vec<f64> = args[3..].iter().map(|w| w.parse().unwrap()).collect();
    let per_second = (1.0 / c.time.sample_time).round() as u64;
    let k = (join - c.time.start) as u64 * per_second;
    let after = [0u64, 1, 10, 100];
    let mut seq = Simulation::new(&c).unwrap();
    let started = std::time::Instant::now();
    seq.step(k).unwrap();
    let mut seq_at = Vec::new();
    let mut done = 0;
    for a in after {
        seq.step((a - done) * per_second).unwrap();
        done = a;
        seq_at.push(seq.clone());
    }
    eprintln!("sequential: {:.2} s", started.elapsed().as_secs_f64());
    for w in ws {
        let s = k - (w * per_second as f64) as u64;
        let mut seg = Simulation::starting_at(&c, s).unwrap();
        seg.step(k - s).unwrap();
        println!("W = {w} s (start {} s)", s as f64 / per_second as f64);
        let mut done = 0;
        for (a, reference) in after.iter().zip(&seq_at) {
            seg.step((a - done) * per_second).unwrap();
            done = *a;
            report(&format!("join+{a} s"), reference, &seg);
        }
    }
}
