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
    // SINGLE=1: every sample stepped on its own (no blocks of samples), to compare.
    if std::env::var_os("SINGLE").is_some() {
        sim.exact.blocks = false;
    }
    let started = std::time::Instant::now();
    sim.run(|_| true).unwrap_or_else(|e| panic!("{e}"));
    let wall = started.elapsed().as_secs_f64();
    let simulated = config.time.end - config.time.start;
    // ROWS=path: the recorded columns, one after the other, as little-endian f64 (to compare
    // two builds' runs value by value).
    if let Ok(path) = std::env::var("ROWS") {
        let bytes: Vec<u8> = sim
            .recorder
            .data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        std::fs::write(path, bytes).expect("write ROWS");
    }
    // FNV-1a over the bits of the final state and of every recorded value: two builds that
    // step alike print the same `bits`.
    let mut bits = 0xcbf2_9ce4_8422_2325u64;
    let recorded = sim.recorder.data.iter().flatten();
    let events = sim
        .events
        .iter()
        .flat_map(|e| [e.t_start, e.t_end, e.min_delta]);
    let extremes = [sim.stats.delta_min, sim.stats.delta_max];
    for &x in sim
        .state
        .iter()
        .chain(recorded)
        .chain(&extremes)
        .chain(events.collect::<Vec<_>>().iter())
    {
        for b in x.to_bits().to_le_bytes() {
            bits = (bits ^ b as u64).wrapping_mul(0x100_0000_01b3);
        }
    }
    println!(
        "{{\"wall_s\": {wall}, \"simulated_s\": {simulated}, \"samples\": {}, \"ns_per_sample\": {}, \"recorded\": {}, \"exact_samples\": {}, \"open_samples\": {}, \"refreshes\": {}, \"open_refreshes\": {}, \"events\": {}, \"steady_samples\": {}, \"clamped_samples\": {}, \"block_samples\": {}, \"bits\": \"{bits:016x}\", \"threads\": {}, \"joins\": {:?}, \"join_difference\": {:e}, \"joins_refused\": {}}}",
        sim.stats.n_samples,
        wall * 1e9 / sim.stats.n_samples as f64,
        sim.recorder.len(),
        sim.exact.exact_samples,
        sim.exact.open_samples,
        sim.exact.refreshes,
        sim.exact.open_refreshes,
        sim.events.len(),
        sim.exact.steady_samples,
        sim.exact.clamped_samples,
        sim.exact.block_samples,
        sim.split.threads,
        sim.split.joins,
        sim.split.join_difference,
        sim.split.joins_refused
    );
}
