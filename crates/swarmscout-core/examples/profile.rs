//! A fixed workload for profilers: `cargo run --release --example profile -- coverage 26 400`.
use swarmscout_core::{run_batch, Config};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let planner = args.get(1).map(String::as_str).unwrap_or("coverage");
    let drones: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(26);
    let runs: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(400);
    let cfg = Config::paper(planner, drones);
    let t = std::time::Instant::now();
    let recs = run_batch(&cfg, 1, 0, runs, 1, None).expect("runs");
    let notified = recs.iter().filter(|r| r.t_notify.is_finite()).count();
    let mean_t: f64 = recs
        .iter()
        .filter(|r| r.t_notify.is_finite())
        .map(|r| r.t_notify)
        .sum::<f64>()
        / notified.max(1) as f64;
    eprintln!(
        "{planner} {drones}: {runs} runs in {:?}, notified {notified}, mean t_notify {mean_t:.1}",
        t.elapsed()
    );
}
