//! Which drones can talk: the radio models behind one [`Links`] trait.
//!
//! - [`Disc`]: the paper's disc graph, one range between drones and one to the base station.
//!   The route searches take a faster path for it (see [`Links::UNIFORM_DISC`]).
//! - [`RadioLinks`]: every other model (per-drone ranges, a probabilistic or log-distance radio,
//!   drones that have not joined or have left), evaluated pair by pair. Random links are drawn
//!   from counter-based keys of `(seed, run, increment, pair)`, so a link does not depend on the
//!   order in which a search asks for it.
//!
//! A new radio model is a [`Radio`] variant with its parameters in [`Config`], one arm in
//! [`RadioLinks::pair`] and one in [`RadioReach::of`] (its longest link), and the same option
//! in the Python `Scenario`; the searches in [`crate::network`] need no change.

use crate::config::{Config, Radio, LINK_TAIL_WIDTHS};
use crate::math;
use crate::rng::{key_uniform, Key};

/// Which links exist. A model must be symmetric (`link(i, j, d2) == link(j, i, d2)`) and never
/// link drones farther apart than [`reach`](Self::reach).
pub trait Links {
    /// Whether this is one disc graph of a single drone-drone range ([`pair_range`](Self::pair_range)
    /// is constant and every drone active): searches may then take each drone out of the grid
    /// when they first reach it, which touches every drone once however dense the swarm.
    const UNIFORM_DISC: bool;
    /// Base station position.
    fn bs(&self) -> (f64, f64);
    /// No drone-drone link is longer than this (m).
    fn reach(&self) -> f64;
    /// Whether drone `i` takes part (senders, relays and receivers).
    fn active(&self, i: usize) -> bool;
    /// Whether drones `i` and `j` at squared distance `d2` are linked.
    fn link(&self, i: usize, j: usize, d2: f64) -> bool;
    /// Whether drone `i` at squared distance `d2` from the BS is linked to it.
    fn bs_link(&self, i: usize, d2: f64) -> bool;
    /// For a disc graph (a pair links iff `d <= pair_range(i, j)`, a drone and the BS iff
    /// `d <= rbs`): `Some((largest pair range, rbs))`; `None` for random links, for which no
    /// route horizon can be proven.
    fn horizon_ranges(&self) -> Option<(f64, f64)>;
    /// The pair's range in a disc graph (m).
    fn pair_range(&self, i: usize, j: usize) -> f64;
}

/// The paper's links: drones within `comm_range` of each other, a drone and the BS within
/// `bs_range`.
#[derive(Clone, Copy, Debug)]
pub struct Disc {
    pub bs: (f64, f64),
    pub comm_range: f64,
    pub bs_range: f64,
}

impl Disc {
    /// The scenario's disc graph (its common ranges).
    pub fn of(cfg: &Config) -> Self {
        Disc {
            bs: cfg.bs(),
            comm_range: cfg.links.comm_range,
            bs_range: cfg.links.bs_range,
        }
    }
}

impl Links for Disc {
    const UNIFORM_DISC: bool = true;
    fn bs(&self) -> (f64, f64) {
        self.bs
    }
    fn reach(&self) -> f64 {
        self.comm_range
    }
    #[inline]
    fn active(&self, _i: usize) -> bool {
        true
    }
    #[inline]
    fn link(&self, _i: usize, _j: usize, d2: f64) -> bool {
        d2 <= self.comm_range * self.comm_range
    }
    #[inline]
    fn bs_link(&self, _i: usize, d2: f64) -> bool {
        d2 <= self.bs_range * self.bs_range
    }
    fn horizon_ranges(&self) -> Option<(f64, f64)> {
        Some((self.comm_range, self.bs_range))
    }
    #[inline]
    fn pair_range(&self, _i: usize, _j: usize) -> f64 {
        self.comm_range
    }
}

/// Shadowing is clipped to this many standard deviations, which bounds the longest link.
const SHADOWING_CLIP: f64 = 6.0;

/// The constants of a scenario's radio, computed once per run.
#[derive(Clone, Copy, Debug)]
pub struct RadioReach {
    /// No link is longer than this (m).
    pub reach: f64,
    /// The largest drone-drone disc range (m).
    pub rmax: f64,
}

impl RadioReach {
    pub fn of(cfg: &Config) -> Self {
        let rmax = cfg.max_comm_range();
        let reach = match cfg.links.radio {
            Radio::Disc => rmax,
            Radio::Probabilistic => rmax + LINK_TAIL_WIDTHS * cfg.links.link_width,
            Radio::LogDistance => {
                let extra = SHADOWING_CLIP * cfg.links.shadowing_sigma_db / (10.0 * cfg.links.path_loss_exponent);
                cfg.log_distance_range() * math::powf(10f64, extra) * (1.0 + 1e-12)
            }
        };
        RadioReach { reach, rmax }
    }
}

/// The links of every radio model, over the active drones, in one increment.
pub struct RadioLinks<'a> {
    pub cfg: &'a Config,
    pub active: &'a [bool],
    pub seed: u64,
    pub run: u64,
    /// The increment whose link draws are used.
    pub inc: u64,
    pub limits: RadioReach,
}

impl RadioLinks<'_> {
    /// Whether the pair `(a, b)` (`b = n` is the BS) at squared distance `d2`, of disc range
    /// `r`, is linked in this increment.
    #[inline]
    fn pair(&self, a: u64, b: u64, d2: f64, r: f64) -> bool {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        match self.cfg.links.radio {
            Radio::Disc => d2 <= r * r,
            Radio::Probabilistic => {
                let d = d2.sqrt();
                let w = self.cfg.links.link_width;
                if d > r + LINK_TAIL_WIDTHS * w {
                    return false;
                }
                let p = 1.0 / (1.0 + math::exp((d - r) / w));
                key_uniform(self.seed, self.run, Key::Link, self.inc, lo, hi) < p
            }
            Radio::LogDistance => {
                let c = self.cfg;
                let d = d2.sqrt();
                if d > self.limits.reach {
                    return false;
                }
                let pl = c.links.path_loss_ref_db
                    + 10.0 * c.links.path_loss_exponent * math::log10(d / c.links.path_loss_ref_distance);
                let shadow = if c.links.shadowing_sigma_db > 0.0 {
                    let u1 = key_uniform(self.seed, self.run, Key::Link, self.inc, lo, hi);
                    let u2 = key_uniform(self.seed, self.run, Key::Link2, self.inc, lo, hi);
                    let z = (-2.0 * math::ln(1.0 - u1)).sqrt() * math::cos(std::f64::consts::TAU * u2);
                    c.links.shadowing_sigma_db * z.clamp(-SHADOWING_CLIP, SHADOWING_CLIP)
                } else {
                    0.0
                };
                c.links.tx_power_dbm - pl - shadow >= c.links.rx_threshold_dbm
            }
        }
    }
}

impl Links for RadioLinks<'_> {
    const UNIFORM_DISC: bool = false;
    fn bs(&self) -> (f64, f64) {
        self.cfg.bs()
    }
    fn reach(&self) -> f64 {
        self.limits.reach
    }
    #[inline]
    fn active(&self, i: usize) -> bool {
        self.active[i]
    }
    #[inline]
    fn link(&self, i: usize, j: usize, d2: f64) -> bool {
        self.pair(i as u64, j as u64, d2, self.pair_range(i, j))
    }
    #[inline]
    fn bs_link(&self, i: usize, d2: f64) -> bool {
        self.pair(i as u64, self.cfg.team.drones as u64, d2, self.cfg.links.bs_range)
    }
    fn horizon_ranges(&self) -> Option<(f64, f64)> {
        (self.cfg.links.radio == Radio::Disc).then_some((self.limits.rmax, self.cfg.links.bs_range))
    }
    #[inline]
    fn pair_range(&self, i: usize, j: usize) -> f64 {
        match self.cfg.links.drone_comm_ranges.as_deref() {
            Some(r) => r[i].min(r[j]),
            None => self.cfg.links.comm_range,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::test_config;
    use crate::network::Network;
    use crate::rng::{Purpose, Rng};

    fn links<'a>(cfg: &'a Config, active: &'a [bool], seed: u64, run: u64, inc: u64) -> RadioLinks<'a> {
        RadioLinks {
            cfg,
            active,
            seed,
            run,
            inc,
            limits: RadioReach::of(cfg),
        }
    }

    #[test]
    fn a_link_needs_the_smaller_of_both_ranges() {
        let mut cfg = test_config();
        cfg.team.drones = 3;
        cfg.links.drone_comm_ranges = Some(vec![100.0, 300.0, 300.0]);
        let active = vec![true, true, false];
        let rule = links(&cfg, &active, 1, 2, 0);
        assert!(rule.link(0, 1, 99.0 * 99.0) && rule.link(1, 0, 100.0 * 100.0));
        assert!(!rule.link(0, 1, 150.0 * 150.0));
        assert!(rule.link(1, 2, 250.0 * 250.0));
        assert!(!rule.active(2));
        assert_eq!(rule.horizon_ranges(), Some((300.0, cfg.links.bs_range)));
    }

    #[test]
    fn general_search_equals_the_disc_search_and_random_links_are_symmetric() {
        let mut cfg = test_config();
        for (n, rc) in [(12usize, 900.0), (80, 450.0)] {
            cfg.team.drones = n;
            cfg.links.comm_range = rc;
            cfg.links.bs_range = rc;
            let active = vec![true; n];
            for trial in 0..10u64 {
                let mut rng = Rng::stream(3, trial, Purpose::Swarm);
                let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
                let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
                let from: Vec<bool> = (0..n).map(|_| rng.uniform() < 0.1).collect();
                let mut net = Network::default();
                cfg.links.radio = Radio::Disc;
                let a = net.route_or_horizon(&xs, &ys, &Disc::of(&cfg), &from, Some(5.0));
                let b = net.route_or_horizon(&xs, &ys, &links(&cfg, &active, 1, trial, 0), &from, Some(5.0));
                match (a, b) {
                    (Ok(x), Ok(y)) => assert_eq!(x, y),
                    (Err(x), Err(y)) => {
                        assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{x} {y}")
                    }
                    other => panic!("{other:?}"),
                }
                let hops_disc = net.hops_to_bs(&xs, &ys, &Disc::of(&cfg)).to_vec();
                let hops_general = net.hops_to_bs(&xs, &ys, &links(&cfg, &active, 1, trial, 0)).to_vec();
                assert_eq!(hops_disc, hops_general);
                cfg.links.radio = Radio::Probabilistic;
                let rule = links(&cfg, &active, 1, trial, 0);
                for i in 0..n {
                    for j in 0..n {
                        let d2 = (xs[i] - xs[j]).powi(2) + (ys[i] - ys[j]).powi(2);
                        assert_eq!(rule.link(i, j, d2), rule.link(j, i, d2));
                    }
                }
                // random links prove no horizon: a failed search never allows skipping
                if let Err(h) = net.route_or_horizon(&xs, &ys, &rule, &from, Some(5.0)) {
                    assert_eq!(h, 0.0);
                }
                assert_eq!(rule.horizon_ranges(), None);
            }
        }
    }

    #[test]
    fn probabilistic_link_rate_follows_the_logistic() {
        let mut cfg = test_config();
        cfg.links.radio = Radio::Probabilistic;
        cfg.links.comm_range = 500.0;
        cfg.links.link_width = 50.0;
        let active = vec![true; 2];
        for (d, p) in [
            (500.0f64, 0.5f64),
            (550.0, 1.0 / (1.0 + math::exp(1f64))),
            (400.0, 1.0 / (1.0 + math::exp(-2f64))),
        ] {
            let m = 40_000u64;
            let k: u64 = (0..m)
                .map(|inc| links(&cfg, &active, 9, 0, inc).link(0, 1, d * d) as u64)
                .sum();
            let sd = (p * (1.0 - p) / m as f64).sqrt();
            assert!(
                (k as f64 / m as f64 - p).abs() < 4.0 * sd,
                "d={d}: {} vs {p}",
                k as f64 / m as f64
            );
        }
    }

    #[test]
    fn log_distance_without_shadowing_is_its_disc() {
        let mut cfg = test_config();
        cfg.links.radio = Radio::LogDistance;
        let r = cfg.log_distance_range();
        assert!((r - 1000.0).abs() < 1e-9);
        let active = vec![true; 2];
        let rule = links(&cfg, &active, 0, 0, 0);
        assert!(rule.link(0, 1, (r * (1.0 - 1e-9)).powi(2)));
        assert!(!rule.link(0, 1, (r * (1.0 + 1e-9)).powi(2)));
    }
}
