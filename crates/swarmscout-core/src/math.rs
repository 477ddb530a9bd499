//! The engine's transcendental functions, from one implementation on every machine.
//!
//! `f64::sin`, `atan2`, `exp` and the others call the C library's `libm`, which differs between
//! C libraries and, within glibc, between CPUs (glibc picks an FMA or a non-FMA code path at
//! start-up). A last-bit difference in a heading changes a chaotic trajectory, so a record
//! could depend on the machine that ran it. These wrappers call the pure-Rust `libm` crate
//! instead, whose results are the same everywhere; `clippy.toml` forbids the `f64` methods in
//! the engine so that no call slips back. Square roots stay `f64::sqrt`: IEEE 754 rounds them
//! correctly, so every machine gives the same bits.

/// Sine and cosine of `x` (radians).
#[inline]
#[must_use]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// Sine of `x` (radians).
#[inline]
#[must_use]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// Cosine of `x` (radians).
#[inline]
#[must_use]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// The angle of the point (`x`, `y`), in (-pi, pi].
#[inline]
#[must_use]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// The arctangent of `x`, in [-pi/2, pi/2].
#[inline]
#[must_use]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// The length sqrt(x^2 + y^2), without overflow or underflow in between.
#[inline]
#[must_use]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// e^x.
#[inline]
#[must_use]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// e^x - 1, accurate for small x.
#[inline]
#[must_use]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// The natural logarithm of `x`.
#[inline]
#[must_use]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// The base-10 logarithm of `x`.
#[inline]
#[must_use]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// `x` to the power `y`.
#[inline]
#[must_use]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn the_functions_are_the_ones_they_name() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b.abs().max(1.0);
        let (s, c) = sin_cos(0.7);
        assert!(close(s, sin(0.7)) && close(c, cos(0.7)));
        assert!(close(s * s + c * c, 1.0));
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert!(close(atan(1.0), PI / 4.0));
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert!(close(hypot(1e300, 1e300) / 1e300, std::f64::consts::SQRT_2));
        assert!(close(exp(1.0), std::f64::consts::E));
        assert!(close(exp_m1(1e-10), 1e-10));
        assert!(close(ln(std::f64::consts::E), 1.0));
        assert_eq!(log10(1000.0), 3.0);
        assert_eq!(powf(10.0, 2.0), 100.0);
    }
}
