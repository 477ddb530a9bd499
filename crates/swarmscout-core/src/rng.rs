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
    fn uniform_mean_is_half() {
        let mut r = Rng::stream(1, 0, Purpose::Swarm);
        let n = 200_000;
        let mean: f64 = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        // sd of the mean = sqrt(1/12 / n) = 6.5e-4; 5 sd
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
    }
}
