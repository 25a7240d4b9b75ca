//! A run split over threads against the sequential run of the same config:
//! `cargo run --release --example split_compare -- CONFIG.json THREADS` prints the wall
//! times, how the run was split, the largest difference of each recorded column over its
//! peak-to-peak after the first join, and whether the bounce events and statistics agree.
use contactroll_dynamics::recorder::COLUMNS;
use contactroll_dynamics::{Config, Simulation};

fn run(c: &Config) -> (Simulation, f64) {
    let mut sim = Simulation::new(c).unwrap_or_else(|e| panic!("{e}"));
    let started = std::time::Instant::now();
    sim.run(|_| true).unwrap_or_else(|e| panic!("{e}"));
    (sim, started.elapsed().as_secs_f64())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let json = std::fs::read_to_string(&args[1]).expect("read config");
    let mut c = Config::from_json(&json).unwrap_or_else(|e| panic!("{e}"));
    c.time.threads = 1;
    let (seq, seq_wall) = run(&c);
    c.time.threads = args[2].parse().expect("THREADS");
    let (split, split_wall) = run(&c);
    println!(
        "sequential {seq_wall:.3} s, split {split_wall:.3} s ({:.2}x): {:?}",
        seq_wall / split_wall,
        split.split
    );
    let rows = seq.recorder.len();
    assert_eq!(rows, split.recorder.len(), "rows");
    let first_join = split.split.joins.first().copied().unwrap_or(f64::INFINITY);
    let from = seq.recorder.data[0].partition_point(|&t| t < first_join);
    let mut worst = (0.0f64, "");
    for (name, (a, b)) in COLUMNS
        .iter()
        .zip(seq.recorder.data.iter().zip(&split.recorder.data))
    {
        let (lo, hi) = a[from..]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        let ptp = hi - lo;
        let d = a[from..]
            .iter()
            .zip(&b[from..])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let rel = if ptp > 0.0 { d / ptp } else { d };
        if rel > worst.0 {
            worst = (rel, name);
        }
        if rel > 0.0 {
            println!("  {name:>12}: max |diff| {d:.3e}, / peak-to-peak {rel:.3e}");
        }
    }
    let before_equal =
        (0..COLUMNS.len()).all(|i| seq.recorder.data[i][..from] == split.recorder.data[i][..from]);
    println!(
        "rows before the first join bit for bit equal: {before_equal}; worst after: {:.3e} ({})",
        worst.0, worst.1
    );
    let same_count = seq.events.len() == split.events.len();
    let event_shift = seq
        .events
        .iter()
        .zip(&split.events)
        .map(|(a, b)| (a.t_start - b.t_start).abs().max((a.t_end - b.t_end).abs()))
        .fold(0.0, f64::max);
    println!(
        "events: {} sequential, {} split, largest time shift {event_shift:.3e} s",
        seq.events.len(),
        split.events.len()
    );
    assert!(same_count, "the same bounce events");
    println!(
        "stats sequential {:?}\nstats split      {:?}",
        seq.stats, split.stats
    );
    println!(
        "exact samples {} / {}",
        seq.exact.exact_samples, split.exact.exact_samples
    );
}
