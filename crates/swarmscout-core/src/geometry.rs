//! Plane geometry: the square area, segments against discs, link expiration times.
//! Knows nothing of drones.

/// Is `(x, y)` inside the closed square `[0, side]^2`?
#[inline]
pub fn inside_square(x: f64, y: f64, side: f64) -> bool {
    (0.0..=side).contains(&x) && (0.0..=side).contains(&y)
}

/// First parameter `s` in `[s_min, 1]` at which the point `a + s d` lies within distance `r`
/// of `c`, or `None`. Exact (roots of the quadratic), not sampled.
#[inline]
pub fn first_hit(ax: f64, ay: f64, dx: f64, dy: f64, cx: f64, cy: f64, r: f64, s_min: f64) -> Option<f64> {
    let fx = ax - cx;
    let fy = ay - cy;
    // inside (or on the circle) at s_min: the hit is s_min itself
    let (gx, gy) = (fx + s_min * dx, fy + s_min * dy);
    if gx * gx + gy * gy <= r * r {
        return Some(s_min);
    }
    let a = dx * dx + dy * dy;
    if a == 0.0 {
        return None;
    }
    let b = fx * dx + fy * dy;
    let c = fx * fx + fy * fy - r * r;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let s1 = (-b - disc.sqrt()) / a;
    if s_min < s1 && s1 <= 1.0 {
        Some(s1)
    } else {
        None
    }
}

/// Time until two nodes at relative position `dp = p_j - p_i` with relative velocity
/// `dv = v_j - v_i` are more than `range` apart (the link expiration time).
/// Infinite when `dv = 0`; 0 when they are already out of range and separating.
#[inline]
pub fn contact_time(dpx: f64, dpy: f64, dvx: f64, dvy: f64, range: f64) -> f64 {
    let a = dvx * dvx + dvy * dvy;
    if a <= 1e-24 {
        return f64::INFINITY;
    }
    let b = dpx * dvx + dpy * dvy;
    let c = dpx * dpx + dpy * dpy - range * range;
    let disc = b * b - a * c;
    if disc < 0.0 {
        return 0.0;
    }
    ((-b + disc.sqrt()) / a).max(0.0)
}

#[inline]
pub fn dist2(ax: f64, ay: f64, bx: f64, by: f64) -> f64 {
    let dx = ax - bx;
    let dy = ay - by;
    dx * dx + dy * dy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hit_from_outside() {
        // from (0,0) to (10,0), disc at (5,0) radius 1: enters at x = 4
        let s = first_hit(0.0, 0.0, 10.0, 0.0, 5.0, 0.0, 1.0, 0.0).unwrap();
        assert!((s - 0.4).abs() < 1e-12);
    }

    #[test]
    fn start_inside_counts_at_s_min() {
        assert_eq!(first_hit(5.0, 0.0, 1.0, 0.0, 5.0, 0.0, 1.0, 0.0), Some(0.0));
        assert_eq!(first_hit(0.0, 0.0, 10.0, 0.0, 5.0, 0.0, 1.0, 0.5), Some(0.5));
    }

    #[test]
    fn miss_and_too_short() {
        assert_eq!(first_hit(0.0, 2.0, 10.0, 0.0, 5.0, 0.0, 1.0, 0.0), None);
        assert_eq!(first_hit(0.0, 0.0, 3.0, 0.0, 5.0, 0.0, 1.0, 0.0), None);
        // passed through before s_min: no hit after it
        assert_eq!(first_hit(0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 0.5, 0.5), None);
    }

    #[test]
    fn contact_time_head_on() {
        // j at distance 0 moving away at 1 m/s, range 10 => 10 s
        assert!((contact_time(0.0, 0.0, 1.0, 0.0, 10.0) - 10.0).abs() < 1e-12);
        // approaching from 5 m at 1 m/s: passes through, leaves at -(-5)+10 = 15 s
        assert!((contact_time(5.0, 0.0, -1.0, 0.0, 10.0) - 15.0).abs() < 1e-12);
        assert!(contact_time(3.0, 0.0, 0.0, 0.0, 10.0).is_infinite());
    }
}
