//! Property tests of the geometric kernels against direct sampling.

use proptest::prelude::*;
use swarmscout_core::geometry::{contact_time, first_hit};
use swarmscout_core::math;

proptest! {
    #[test]
    fn first_hit_is_the_first_sampled_entry(ax in -50.0..50.0f64, ay in -50.0..50.0f64,
            dx in -40.0..40.0f64, dy in -40.0..40.0f64, r in 1.0..20.0f64) {
        let hit = first_hit(ax, ay, dx, dy, 0.0, 0.0, r, 0.0);
        let inside = |s: f64| math::hypot(ax + s * dx, ay + s * dy) <= r;
        let n = 20_000;
        let sampled = (0..=n).map(|k| k as f64 / n as f64).find(|&s| inside(s));
        match (hit, sampled) {
            (Some(h), Some(s)) => {
                prop_assert!(h <= s + 1e-9);
                prop_assert!(s - h <= 1.0 / n as f64 + 1e-9);
                prop_assert!(math::hypot(ax + h * dx, ay + h * dy) <= r * (1.0 + 1e-9));
            }
            (None, Some(s)) => prop_assert!(false, "missed a hit at {s}"),
            (Some(h), None) => {
                // a graze between samples: the hit point must be on the circle
                prop_assert!((math::hypot(ax + h * dx, ay + h * dy) - r).abs() < 1e-6 * r.max(1.0));
            }
            (None, None) => {}
        }
    }

    #[test]
    fn contact_time_is_when_the_link_breaks(px in -9.0..9.0f64, py in -9.0..9.0f64,
            vx in -3.0..3.0f64, vy in -3.0..3.0f64) {
        let range = 10.0;
        prop_assume!(math::hypot(px, py) <= range);
        prop_assume!(math::hypot(vx, vy) > 1e-3);
        let t = contact_time(px, py, vx, vy, range);
        prop_assert!(t >= 0.0);
        let d = |t: f64| math::hypot(px + vx * t, py + vy * t);
        prop_assert!((d(t) - range).abs() < 1e-6);
        // in range just before, out of range just after
        prop_assert!(d(t + 1e-3) > range);
    }
}
