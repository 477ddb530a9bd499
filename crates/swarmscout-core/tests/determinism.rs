//! Results depend on (scenario, seed, run) only: not on threads, nor on how runs are split.

use swarmscout_core::{run_batch, Config};

fn config(planner: &str, drones: usize, mission: f64) -> Config {
    let json = format!(
        r#"{{"planner":"{planner}","drones":{drones},"area_side":4000.0,"mission_time":{mission},"speed":5.0,
        "sensing_range":500.0,"comm_range":1000.0,"bs_range":1000.0,"decision_period":2.0,"time_step":0.1,
        "steps_per_decision":20,"speed_model":"uniform","initial_heading":"uniform","launch":"bs","boundary_rule":"resample",
        "boundary_resets_timer":false,"decision_every":"period","coverage_neighbor_range":"comm",
        "repulsion_gain":1.0,"predict_moves":"all","predict_boundary":"straight","next_hop_tie":"nearest",
        "last_contact_point":"link_break","info":"component","target_start":"zero","target_start_time":0.0,
        "detection":"exact","immediate_check":"instant"}}"#
    );
    Config::from_json(&json).expect("valid config")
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
    cfg.time_step = f64::NAN;
    assert!(run_batch(&cfg, 0, 0, 1, 1, None).is_err());
    let mut cfg = config("coverage", 5, 100.0);
    cfg.drones = 0;
    assert!(run_batch(&cfg, 0, 0, 1, 1, None).is_err());
    assert!(Config::from_json("{\"planner\": 3}").is_err());
}
