//! The one place that creates random streams.
//!
//! Every run's randomness is derived from `(seed, run index, purpose)` alone, so a run gives the
//! same result whichever thread runs it and however the runs are split into chunks or tasks.
//! Separate purposes give independent streams: the target of run `k` is the same for every
//! planner and scenario sharing the seed (common random numbers).

/// What a stream is used for. Each purpose has its own independent stream per run.
#[derive(Clone, Copy, Debug)]
pub enum Purpose {
    /// Target position and appearance time.
    Target = 1,
    /// Initial placement, headings, speeds and every draw during the run.
    Swarm = 2,
}

/// Keys of the counter-based draws ([`key_uniform`]): one per kind of event, so that two kinds
/// never share a draw. Counter-based draws depend on their key alone, never on the order in
/// which the engine asks for them.
#[derive(Clone, Copy, Debug)]
pub enum Key {
    /// One look of a drone at the target (probabilistic detection).
    Look = 11,
    /// A false alarm of a drone in an increment.
    FalseAlarm = 12,
    /// The state of one link in one increment (probabilistic radio, shadowing).
    Link = 13,
    /// The second uniform of a link's shadowing (Box-Muller).
    Link2 = 14,
    /// The stream of a run's further targets (`targets` > 1).
    Target = 15,
    /// How early a protocol message (hello, topology) is sent (`network = "protocol"`).
    Jitter = 16,
    /// Whether one reception of a protocol message or notification is lost.
    Message = 17,
}

/// A 64-bit hash of `(seed, run, key, counter, a, b)`: SplitMix64's finaliser chained over the
/// words, so that each word changes every output bit. Used as a counter-based generator.
#[inline]
pub fn key_hash(seed: u64, run: u64, key: Key, counter: u64, a: u64, b: u64) -> u64 {
    KeyStream::new(seed, run, key).hash(counter, a, b)
}

/// Uniform in [0, 1) from [`key_hash`], 53 bits.
#[inline]
pub fn key_uniform(seed: u64, run: u64, key: Key, counter: u64, a: u64, b: u64) -> f64 {
    KeyStream::new(seed, run, key).uniform(counter, a, b)
}

/// [`key_hash`] with `(seed, run, key)` fixed: the chain over those words done once, for a
/// model that draws many times under one key.
#[derive(Clone, Copy, Debug)]
pub struct KeyStream(u64);

impl KeyStream {
    #[inline]
    pub fn new(seed: u64, run: u64, key: Key) -> Self {
        KeyStream(chain(chain(seed ^ 0x5851_F42D_4C95_7F2D, run), key as u64))
    }

    /// `key_hash(seed, run, key, counter, a, b)`.
    #[inline]
    pub fn hash(self, counter: u64, a: u64, b: u64) -> u64 {
        chain(chain(chain(self.0, counter), a), b)
    }

    /// `key_uniform(seed, run, key, counter, a, b)`.
    #[inline]
    pub fn uniform(self, counter: u64, a: u64, b: u64) -> f64 {
        (self.hash(counter, a, b) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// One link of [`key_hash`]'s chain: word `w` mixed into `h`.
#[inline(always)]
fn chain(h: u64, w: u64) -> u64 {
    let mut st = h ^ w.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    splitmix64(&mut st)
}

#[inline]
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256++ (Blackman and Vigna), seeded through SplitMix64.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// The stream of `(seed, run, purpose)`.
    pub fn stream(seed: u64, run: u64, purpose: Purpose) -> Self {
        // Mix the key through SplitMix64 so nearby keys give unrelated states.
        let mut k = seed;
        let a = splitmix64(&mut k);
        let mut k2 = a ^ run.wrapping_mul(0xD6E8_FEB8_6659_FD93);
        let b = splitmix64(&mut k2);
        let mut k3 = b ^ (purpose as u64).wrapping_mul(0xA076_1D64_78BD_642F);
        let mut s = [0u64; 4];
        for v in s.iter_mut() {
            *v = splitmix64(&mut k3);
        }
        if s == [0; 4] {
            s[0] = 1;
        }
        Rng { s }
    }

    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform angle in [0, 2pi).
    #[inline]
    pub fn angle(&mut self) -> f64 {
        self.uniform() * std::f64::consts::TAU
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = Rng::stream(7, 3, Purpose::Swarm);
        let mut b = Rng::stream(7, 3, Purpose::Swarm);
        let mut c = Rng::stream(7, 4, Purpose::Swarm);
        let mut d = Rng::stream(7, 3, Purpose::Target);
        let xa: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let xb: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let xc: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        let xd: Vec<u64> = (0..8).map(|_| d.next_u64()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
        assert_ne!(xa, xd);
    }

    #[test]
    fn key_hash_is_a_function_of_its_key_only() {
        let a = key_hash(3, 5, Key::Link, 17, 2, 9);
        assert_eq!(a, key_hash(3, 5, Key::Link, 17, 2, 9));
        // every word of the key matters
        for other in [
            key_hash(4, 5, Key::Link, 17, 2, 9),
            key_hash(3, 6, Key::Link, 17, 2, 9),
            key_hash(3, 5, Key::Look, 17, 2, 9),
            key_hash(3, 5, Key::Link, 18, 2, 9),
            key_hash(3, 5, Key::Link, 17, 3, 9),
            key_hash(3, 5, Key::Link, 17, 2, 10),
            key_hash(3, 5, Key::Link, 17, 9, 2),
        ] {
            assert_ne!(a, other);
        }
    }

    #[test]
    fn key_uniform_is_uniform_and_uncorrelated_across_counters() {
        let n = 200_000u64;
        let us: Vec<f64> = (0..n).map(|c| key_uniform(1, 0, Key::Look, c, 7, 0)).collect();
        let mean = us.iter().sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
        assert!(us.iter().all(|&u| (0.0..1.0).contains(&u)));
        // ten equal bins: chi-square with 9 dof, 99.9% quantile 27.9
        let mut bins = [0f64; 10];
        for &u in &us {
            bins[(u * 10.0) as usize] += 1.0;
        }
        let e = n as f64 / 10.0;
        let chi2: f64 = bins.iter().map(|b| (b - e) * (b - e) / e).sum();
        assert!(chi2 < 27.9, "chi2 {chi2}");
        // lag-1 correlation of consecutive counters
        let m = mean;
        let cov: f64 = us.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum::<f64>() / (n - 1) as f64;
        let var: f64 = us.iter().map(|u| (u - m) * (u - m)).sum::<f64>() / n as f64;
        assert!((cov / var).abs() < 0.01, "lag-1 correlation {}", cov / var);
    }

    #[test]
    fn uniform_mean_is_half() {
        let mut r = Rng::stream(1, 0, Purpose::Swarm);
        let n = 200_000;
        let mean: f64 = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        // sd of the mean = sqrt(1/12 / n) = 6.5e-4; 5 sd
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
    }
}
