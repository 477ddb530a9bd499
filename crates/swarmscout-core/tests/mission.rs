//! A mission gives the same record however it is stepped or steered.

use std::sync::Arc;

use swarmscout_core::config::{BoundaryRule, DetectionModel, Info, Radio, SpeedModel, TargetStart};
use swarmscout_core::{record_run, run_batch, Config, Mission, Options};

fn scenarios() -> Vec<Config> {
    let mut out = Vec::new();
    for planner in [
        "coverage",
        "connectivity",
        "hybrid",
        "detect_then_deliver",
        "lawnmower",
        "random_direction",
    ] {
        let mut c = Config::paper(planner, 12);
        c.world.mission_time = 900.0;
        out.push(c);
    }
    let mut c = Config::paper("connectivity", 20);
    c.team.speed_model = SpeedModel::UniformPerDecision;
    c.notify.info = Info::Component;
    c.motion.boundary_rule = BoundaryRule::Reflect;
    c.motion.boundary_resets_timer = true;
    c.world.mission_time = 700.0;
    out.push(c);
    let mut c = Config::paper("coverage", 10);
    c.links.radio = Radio::Probabilistic;
    c.sensing.detection_model = DetectionModel::Probabilistic;
    c.sensing.detection_p0 = 0.6;
    c.sensing.false_alarm_rate = 1e-4;
    c.team.drone_join_times = Some((0..10).map(|i| 30.0 * i as f64).collect());
    c.team.battery_time = Some(500.0);
    c.target.target_speed = 1.0;
    c.target.target_start = TargetStart::Fixed;
    c.target.target_start_time = 100.0;
    c.world.mission_time = 800.0;
    out.push(c);
    out
}

fn mission(cfg: &Config, run: u64, opts: Options) -> Mission {
    Mission::new(Arc::new(cfg.clone()), 5, run, 0, None, opts).expect("a valid scenario")
}

#[test]
fn stepping_by_increment_by_decision_or_to_the_end_gives_the_batch_record() {
    for cfg in scenarios() {
        let batch = run_batch(&cfg, 5, 0, 6, 1, None).expect("runs");
        for run in 0..6u64 {
            let whole = mission(&cfg, run, Options::default()).run();
            let mut by_inc = mission(&cfg, run, Options::default());
            while by_inc.step_increment() {}
            let mut by_dec = mission(&cfg, run, Options::default());
            while by_dec.step_decision() {}
            // mixed: a few increments, then a decision, and so on
            let mut mixed = mission(&cfg, run, Options::default());
            let mut k = 0;
            while if k % 3 == 0 {
                mixed.step_decision()
            } else {
                mixed.step_increment()
            } {
                k += 1;
            }
            let (recorded, _) = record_run(&cfg, 5, run, None, true).expect("a recording");
            let name = &cfg.planner;
            assert!(batch[run as usize].same_bits(&whole), "{name} run {run}: run()");
            for (how, rec) in [
                ("increments", by_inc.record()),
                ("decisions", by_dec.record()),
                ("mixed", mixed.record()),
                ("recorder", recorded),
            ] {
                assert!(whole.same_bits(&rec), "{name} run {run}: {how}\n{whole:?}\n{rec:?}");
            }
        }
    }
}

#[test]
fn driving_with_the_planners_own_headings_gives_its_record() {
    for cfg in scenarios() {
        for run in 0..4u64 {
            let own = mission(&cfg, run, Options::default()).run();
            let mut m = mission(&cfg, run, Options::default());
            while !m.is_done() {
                let h = m.planned_headings().expect("at a decision").to_vec();
                m.set_headings(&h).expect("valid headings");
                m.step_decision();
            }
            assert!(own.same_bits(&m.record()), "{} run {run}", cfg.planner);
        }
    }
}

#[test]
fn observed_positions_mid_period_are_the_stepped_ones() {
    for cfg in scenarios() {
        let mut fast = mission(&cfg, 1, Options::default());
        let mut fine = mission(
            &cfg,
            1,
            Options {
                every_increment: true,
                until_end: false,
            },
        );
        let (mut ax, mut ay, mut bx, mut by) = (vec![], vec![], vec![], vec![]);
        for _ in 0..400 {
            let a = fast.step_increment();
            let b = fine.step_increment();
            assert_eq!(a, b);
            assert_eq!(fast.time().to_bits(), fine.time().to_bits());
            fast.positions(&mut ax, &mut ay);
            fine.positions(&mut bx, &mut by);
            assert_eq!(ax, fine.swarm().x, "{}", cfg.planner);
            assert_eq!(ay, by);
            assert_eq!(fast.knows(), fine.knows());
        }
    }
}

#[test]
fn steering_refuses_what_it_cannot_do() {
    let cfg = Config::paper("coverage", 4);
    let mut m = mission(&cfg, 0, Options::default());
    assert!(m.set_headings(&[0.0; 3]).unwrap_err().contains("3 values for 4 drones"));
    assert!(m
        .set_headings(&[0.0, f64::NAN, 0.0, 0.0])
        .unwrap_err()
        .contains("finite"));
    m.step_increment();
    assert!(m.planned_headings().unwrap_err().contains("between two decisions"));
    m.run();
    assert!(m.is_done());
    assert!(m.planned_headings().unwrap_err().contains("over"));
    assert!(Mission::new(Arc::new(cfg.clone()), 0, 0, 1, None, Options::default())
        .err()
        .unwrap()
        .contains("target"));
}

#[test]
fn outside_headings_steer_the_swarm() {
    let cfg = Config::paper("coverage", 3);
    let mut m = mission(&cfg, 0, Options::default());
    m.set_headings(&[0.0, 0.0, 0.0]).unwrap();
    m.step_decision();
    let (mut xs, mut ys) = (vec![], vec![]);
    m.positions(&mut xs, &mut ys);
    for i in 0..3 {
        // due east for one period of 2 s at 5 m/s from the BS
        assert!((xs[i] - (2000.0 + 10.0)).abs() < 1e-9 && (ys[i] - 2000.0).abs() < 1e-9);
    }
    assert!((m.time() - 2.0).abs() < 1e-12);
}
