//! The protocol network (`network = "protocol"`): deterministic, stepping-independent, and
//! with every message lost the planners act as if alone.

use std::sync::Arc;

use swarmscout_core::config::{Info, NetworkModel};
use swarmscout_core::{run_batch, Config, Mission, Options};

fn protocol(planner: &str, drones: usize, mission: f64) -> Config {
    let mut cfg = Config::paper(planner, drones);
    cfg.world.mission_time = mission;
    cfg.network.network = NetworkModel::Protocol;
    cfg
}

#[test]
fn identical_for_any_thread_count_and_split() {
    for planner in ["coverage", "connectivity", "detect_then_deliver", "hybrid"] {
        let mut cfg = protocol(planner, 12, 900.0);
        cfg.network.message_loss = 0.1;
        cfg.network.dead_reckoning = true;
        cfg.notify.info = Info::Component;
        let one = run_batch(&cfg, 42, 0, 24, 1, None).unwrap();
        let two = run_batch(&cfg, 42, 0, 24, 2, None).unwrap();
        let mut split = run_batch(&cfg, 42, 0, 7, 2, None).unwrap();
        split.extend(run_batch(&cfg, 42, 7, 17, 1, None).unwrap());
        for k in 0..24 {
            assert!(one[k].same_bits(&two[k]), "{planner} run {k}: 1 vs 2 threads");
            assert!(one[k].same_bits(&split[k]), "{planner} run {k}: split");
        }
        assert!(one.iter().any(|r| r.t_notify.is_finite()), "{planner}: no run notified");
    }
}

#[test]
fn stepping_by_increments_gives_the_same_record() {
    let cfg = Arc::new(protocol("connectivity", 10, 900.0));
    for run in 0..6 {
        let mut a = Mission::new(cfg.clone(), 5, run, 0, None, Options::default()).unwrap();
        let mut b = Mission::new(cfg.clone(), 5, run, 0, None, Options::default()).unwrap();
        let ra = a.run();
        while b.step_increment() {}
        assert!(ra.same_bits(&b.record()), "run {run}");
    }
}

#[test]
fn with_every_message_lost_a_drone_plans_alone_and_never_notifies() {
    // the coverage planner with no neighbour flies straight on, as random_direction does
    let mut cfg = protocol("coverage", 10, 1200.0);
    cfg.network.message_loss = 1.0;
    let mut alone = Config::paper("random_direction", 10);
    alone.world.mission_time = 1200.0;
    let lost = run_batch(&cfg, 3, 0, 30, 2, None).unwrap();
    let free = run_batch(&alone, 3, 0, 30, 2, None).unwrap();
    let mut detected = 0;
    for (a, b) in lost.iter().zip(&free) {
        assert_eq!(a.t_detect.to_bits(), b.t_detect.to_bits(), "run {}", a.run);
        assert_eq!(a.detector, b.detector, "run {}", a.run);
        assert!(a.t_notify.is_nan(), "run {} notified with every message lost", a.run);
        detected += a.t_detect.is_finite() as usize;
    }
    assert!(detected > 5, "only {detected} detections: the check says little");
}

#[test]
fn the_views_follow_the_messages() {
    let cfg = Arc::new(protocol("coverage", 6, 600.0));
    let mut m = Mission::new(cfg, 1, 0, 0, None, Options::default()).unwrap();
    // at the start nobody has heard anybody
    assert!(m.views().unwrap().heard.iter().all(|t| t.is_empty()));
    m.step_decision();
    m.step_decision();
    // the drones launch together above the BS: after two periods every drone heard the others
    let v = m.views().unwrap().clone();
    for (i, table) in v.heard.iter().enumerate() {
        assert_eq!(table.len(), 5, "drone {i}: {table:?}");
        assert!(table.iter().all(|h| h.t <= m.time() && h.t > 0.0));
    }
    assert!(v.next_hop.iter().all(|&h| h == -2), "{:?}", v.next_hop);
}

#[test]
fn external_views_are_what_the_planners_read() {
    let mut cfg = protocol("coverage", 3, 600.0);
    cfg.network.hello_interval = 1.0;
    let cfg = Arc::new(cfg);
    let mut m = Mission::new(cfg.clone(), 2, 0, 0, None, Options::default()).unwrap();
    m.use_external_views().unwrap();
    // no views: every drone keeps its launch heading
    let launch = m.swarm().heading.clone();
    assert_eq!(m.planned_headings().unwrap(), &launch[..]);
    assert!(m
        .set_views(swarmscout_core::network::protocol::Views::empty(3))
        .is_err());
    m.step_decision();
    // drone 0 hears drone 1 right beside it, to its east: it turns away, west
    let me = (m.swarm().x[0], m.swarm().y[0]);
    let mut views = swarmscout_core::network::protocol::Views::empty(3);
    views.heard[0].push(swarmscout_core::network::protocol::Heard::new(
        1,
        (me.0 + 1.0, me.1),
        0.0,
        5.0,
        m.time(),
        false,
    ));
    m.set_views(views.clone()).unwrap();
    assert_eq!(m.views().unwrap(), &views);
    let h = m.planned_headings().unwrap().to_vec();
    assert!(
        (swarmscout_core::math::cos(h[0]) + 1.0).abs() < 1e-3,
        "drone 0 heads {}",
        h[0]
    );
    assert_eq!(h[1], m.swarm().heading[1]);
    assert!(m.deliver_notification(m.time(), 1).is_err(), "nothing detected yet");
    assert_eq!(m.next_decision_time(), m.time() + cfg.timing.decision_period);
}

#[test]
fn protocol_fields_need_the_protocol_network() {
    let mut cfg = Config::paper("coverage", 6);
    cfg.network.hello_interval = 1.0;
    let err = cfg.validate().unwrap_err();
    assert_eq!(err.fields, ["hello_interval", "network"], "{err}");
    cfg.network.network = NetworkModel::Protocol;
    assert!(cfg.validate().is_ok());
    cfg.sensing.false_alarm_rate = 0.01;
    assert_eq!(cfg.validate().unwrap_err().fields, ["false_alarm_rate", "network"]);
    let mut cfg = protocol("static", 6, 600.0);
    cfg.network.network = NetworkModel::Protocol;
    let err = swarmscout_core::mission::check_scenario(&cfg).unwrap_err();
    assert_eq!(err.fields, ["network", "planner"], "{err}");
}
