//! Results depend on (scenario, seed, run) only: not on threads, nor on how runs are split.

use swarmscout_core::{run_batch, Config};

fn config(planner: &str, drones: usize, mission: f64) -> Config {
    let mut cfg = Config::paper(planner, drones);
    cfg.world.mission_time = mission;
    cfg.team.speed_model = swarmscout_core::config::SpeedModel::Uniform;
    cfg.notify.info = swarmscout_core::config::Info::Component;
    cfg
}

#[test]
fn identical_for_any_thread_count_and_split() {
    for planner in ["coverage", "connectivity", "static"] {
        let cfg = config(planner, 60, 600.0);
        let one = run_batch(&cfg, 42, 0, 40, 1, None).unwrap();
        let two = run_batch(&cfg, 42, 0, 40, 2, None).unwrap();
        let mut split = run_batch(&cfg, 42, 0, 13, 2, None).unwrap();
        split.extend(run_batch(&cfg, 42, 13, 27, 1, None).unwrap());
        for k in 0..40 {
            assert!(one[k].same_bits(&two[k]), "{planner} run {k}: 1 vs 2 threads");
            assert!(one[k].same_bits(&split[k]), "{planner} run {k}: split");
        }
    }
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let mut cfg = config("coverage", 5, 100.0);
    cfg.planner = "nope".into();
    let err = run_batch(&cfg, 0, 0, 1, 1, None).unwrap_err();
    assert!(err.contains("unknown planner"), "{err}");
    let mut cfg = config("coverage", 5, 100.0);
    cfg.timing.time_step = f64::NAN;
    assert!(run_batch(&cfg, 0, 0, 1, 1, None).is_err());
    let mut cfg = config("coverage", 5, 100.0);
    cfg.team.drones = 0;
    assert!(run_batch(&cfg, 0, 0, 1, 1, None).is_err());
    assert!(Config::from_json("{\"planner\": 3}").is_err());
}
