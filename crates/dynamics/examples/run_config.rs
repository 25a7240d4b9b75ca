//! Run a core config (JSON file) and print the wall time: `cargo run --release --example
//! run_config -- config.json`. Used by benchmarks/ and for profiling without Python.
use contactroll_dynamics::{Config, Simulation};

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: run_config CONFIG.json");
    let json = std::fs::read_to_string(&path).expect("read config");
    let config = Config::from_json(&json).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Simulation::new(&config).unwrap_or_else(|e| panic!("{e}"));
    let started = std::time::Instant::now();
    sim.run(|_| true).unwrap_or_else(|e| panic!("{e}"));
    let wall = started.elapsed().as_secs_f64();
    let simulated = config.time.end - config.time.start;
    println!(
        "{{\"wall_s\": {wall}, \"simulated_s\": {simulated}, \"samples\": {}, \"ns_per_sample\": {}, \"recorded\": {}, \"exact_samples\": {}, \"open_samples\": {}, \"refreshes\": {}, \"open_refreshes\": {}, \"events\": {}, \"threads\": {}, \"joins\": {:?}, \"join_difference\": {:e}, \"joins_refused\": {}}}",
        sim.stats.n_samples,
        wall * 1e9 / sim.stats.n_samples as f64,
        sim.recorder.len(),
        sim.exact.exact_samples,
        sim.exact.open_samples,
        sim.exact.refreshes,
        sim.exact.open_refreshes,
        sim.events.len(),
        sim.split.threads,
        sim.split.joins,
        sim.split.join_difference,
        sim.split.joins_refused
    );
}
