use criterion::{criterion_group, criterion_main, Criterion};
use swarmscout_core::{run_batch, Config};

fn config(planner: &str, drones: usize) -> Config {
    Config::paper(planner, drones)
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
    use swarmscout_core::network::Network;
    use swarmscout_core::radio::Disc;
    use swarmscout_core::rng::{Purpose, Rng};
    let mut g = c.benchmark_group("network");
    for (n, side) in [(26usize, 4000.0), (1000, 24807.0), (10000, 78446.0)] {
        let mut rng = Rng::stream(3, n as u64, Purpose::Swarm);
        let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * side).collect();
        let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * side).collect();
        let links = Disc {
            bs: (side / 2.0, side / 2.0),
            comm_range: 1000.0,
            bs_range: 1000.0,
        };
        let mut net = Network::default();
        g.bench_function(format!("hops_to_bs_{n}"), |b| {
            b.iter(|| net.hops_to_bs(&xs, &ys, &links)[0])
        });
        let from: Vec<bool> = (0..n).map(|i| i == 0).collect();
        g.bench_function(format!("route_or_horizon_{n}"), |b| {
            b.iter(|| net.route_or_horizon(&xs, &ys, &links, &from, Some(5.0)))
        });
    }
    g.finish();
}

criterion_group!(network, bench_network);
criterion_main!(benches, network);
