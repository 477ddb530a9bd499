//! A fixed workload for profilers: `cargo run --release --example profile -- coverage 26 400`.
use swarmscout_core::{run_batch, Config};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let planner = args.get(1).map(String::as_str).unwrap_or("coverage");
    let drones: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(26);
    let runs: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(400);
    let json = format!(
        r#"{{"planner":"{planner}","drones":{drones},"area_side":4000.0,"mission_time":2500.0,"speed":5.0,
        "sensing_range":500.0,"comm_range":1000.0,"bs_range":1000.0,"decision_period":2.0,"time_step":0.1,
        "steps_per_decision":20,"speed_model":"fixed","initial_heading":"uniform","launch":"bs","boundary_rule":"resample",
        "boundary_resets_timer":false,"decision_every":"period","coverage_neighbor_range":"comm",
        "repulsion_gain":1.0,"predict_moves":"all","predict_boundary":"straight","next_hop_tie":"nearest",
        "last_contact_point":"link_break","info":"sensed","target_start":"zero","target_start_time":0.0,
        "detection":"exact","immediate_check":"instant"}}"#
    );
    let cfg = Config::from_json(&json).expect("valid config");
    let t = std::time::Instant::now();
    let recs = run_batch(&cfg, 1, 0, runs, 1, None).expect("runs");
    let notified = recs.iter().filter(|r| r.t_notify.is_finite()).count();
    let mean_t: f64 = recs.iter().filter(|r| r.t_notify.is_finite()).map(|r| r.t_notify).sum::<f64>() / notified.max(1) as f64;
    eprintln!("{planner} {drones}: {runs} runs in {:?}, notified {notified}, mean t_notify {mean_t:.1}", t.elapsed());
}
