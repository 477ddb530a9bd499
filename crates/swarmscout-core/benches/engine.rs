use criterion::{criterion_group, criterion_main, Criterion};
use swarmscout_core::{run_batch, Config};

fn config(planner: &str, drones: usize) -> Config {
    let json = format!(
        r#"{{"planner":"{planner}","drones":{drones},"area_side":4000.0,"mission_time":2500.0,"speed":5.0,
        "sensing_range":500.0,"comm_range":1000.0,"bs_range":1000.0,"decision_period":2.0,"time_step":0.1,
        "steps_per_decision":20,"speed_model":"fixed","initial_heading":"uniform","launch":"bs","boundary_rule":"resample",
        "boundary_resets_timer":false,"decision_every":"period","coverage_neighbor_range":"comm",
        "repulsion_gain":1.0,"predict_moves":"all","predict_boundary":"straight","next_hop_tie":"nearest",
        "last_contact_point":"link_break","info":"sensed","target_start":"zero","target_start_time":0.0,
        "detection":"exact","immediate_check":"instant"}}"#
    );
    Config::from_json(&json).expect("valid config")
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("runs");
    g.sample_size(10);
    for planner in ["coverage", "connectivity"] {
        for drones in [6usize, 26] {
            let cfg = config(planner, drones);
            g.bench_function(format!("{planner}_{drones}_x50"), |b| {
                b.iter(|| run_batch(&cfg, 1, 0, 50, 1, None).expect("runs"))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);


fn bench_network(c: &mut Criterion) {
    use swarmscout_core::network::{Links, Network};
    use swarmscout_core::rng::{Purpose, Rng};
    let mut g = c.benchmark_group("network");
    for (n, side) in [(26usize, 4000.0), (1000, 24807.0), (10000, 78446.0)] {
        let mut rng = Rng::stream(3, n as u64, Purpose::Swarm);
        let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * side).collect();
        let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * side).collect();
        let links = Links { bs: (side / 2.0, side / 2.0), comm_range: 1000.0, bs_range: 1000.0 };
        let mut net = Network::default();
        g.bench_function(format!("hops_to_bs_{n}"), |b| b.iter(|| net.hops_to_bs(&xs, &ys, &links)[0]));
        let from: Vec<bool> = (0..n).map(|i| i == 0).collect();
        g.bench_function(format!("route_or_horizon_{n}"), |b| {
            b.iter(|| net.route_or_horizon(&xs, &ys, &links, &from, Some(5.0)))
        });
    }
    g.finish();
}

criterion_group!(network, bench_network);
criterion_main!(benches, network);
