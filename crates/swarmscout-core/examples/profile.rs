//! A fixed workload for profilers: `cargo run --release --example profile -- coverage 26 400`.
//! With a fourth argument `dense`, the constant-density scaling scenario of `swarmscout bench`
//! (area grown with the team, drones spread at launch, target in the last increment, 200 s).
//! With `best` instead, the readings of scenarios/paper_best_reading.toml (decisions at every
//! 0.2 s increment, predictions moving only the neighbours, ...).
//! One thread unless the environment variable `T` gives another count (0: all cores); `RC`
//! sets r_c (m); `NET=protocol` runs the protocol network (`TC=mpr` with `tc_senders = "mpr"`).
use swarmscout_core::config::{
    DecisionEvery, Detection, Info, InitialHeading, LastContactPoint, PredictBoundary, PredictMoves,
};
use swarmscout_core::{run_batch, Config};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let planner = args.get(1).map(String::as_str).unwrap_or("coverage");
    let drones: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(26);
    let runs: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(400);
    let mut cfg = Config::paper(planner, drones);
    if args.get(4).map(String::as_str) == Some("dense") {
        cfg.world.area_side = 4000.0 * (drones as f64 / 26.0).sqrt();
        cfg.links.bs_range = cfg.links.comm_range;
        cfg.world.mission_time = 200.0;
        cfg.team.launch = swarmscout_core::config::Launch::Uniform;
        cfg.target.target_start = swarmscout_core::config::TargetStart::Fixed;
        cfg.target.target_start_time = 199.95;
    }
    if args.get(4).map(String::as_str) == Some("best") {
        cfg.timing.decision_every = DecisionEvery::Increment;
        cfg.timing.time_step = 0.2;
        cfg.sensing.detection = Detection::IncrementEnd;
        cfg.motion.boundary_resets_timer = true;
        cfg.team.initial_heading = InitialHeading::Spread;
        cfg.planners.repulsion_gain = 0.25;
        cfg.planners.predict_moves = PredictMoves::Neighbors;
        cfg.planners.predict_boundary = PredictBoundary::Clip;
        cfg.planners.last_contact_point = LastContactPoint::NeighborPosition;
        cfg.notify.info = Info::Component;
    }
    if std::env::var("NET").as_deref() == Ok("protocol") {
        cfg.network.network = swarmscout_core::config::NetworkModel::Protocol;
        if std::env::var("TC").as_deref() == Ok("mpr") {
            cfg.network.tc_senders = swarmscout_core::config::TcSenders::Mpr;
        }
    }
    if let Some(rc) = std::env::var("RC").ok().and_then(|s| s.parse::<f64>().ok()) {
        cfg.links.comm_range = rc;
        cfg.links.bs_range = rc;
    }
    let t = std::time::Instant::now();
    let recs = run_batch(
        &cfg,
        1,
        0,
        runs,
        std::env::var("T").ok().and_then(|s| s.parse().ok()).unwrap_or(1),
        None,
    )
    .expect("runs");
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
