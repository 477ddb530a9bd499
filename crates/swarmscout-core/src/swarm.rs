//! Drone state as plain arrays (structure of arrays): positions, headings, speeds.

use crate::math;

/// The state of every drone. Headings are kept together with their unit vectors.
#[derive(Clone, Debug, Default)]
pub struct Swarm {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub heading: Vec<f64>,
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub speed: Vec<f64>,
}

impl Swarm {
    /// `n` drones at `(x, y)`, heading 0, speed 0.
    pub fn at(n: usize, x: f64, y: f64) -> Self {
        Swarm {
            x: vec![x; n],
            y: vec![y; n],
            heading: vec![0.0; n],
            ux: vec![1.0; n],
            uy: vec![0.0; n],
            speed: vec![0.0; n],
        }
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    #[inline]
    pub fn set_heading(&mut self, i: usize, theta: f64) {
        self.heading[i] = theta;
        let (s, c) = math::sin_cos(theta);
        self.ux[i] = c;
        self.uy[i] = s;
    }

    /// Velocity of drone `i` (m/s).
    #[inline]
    pub fn velocity(&self, i: usize) -> (f64, f64) {
        (self.speed[i] * self.ux[i], self.speed[i] * self.uy[i])
    }
}
