//! Positions in; neighbour sets and shortest-hop routes to the base station out. No motion.
//!
//! [`Grid`] buckets positions for neighbour queries; [`Network`] holds the reusable buffers of
//! the breadth-first searches, which are generic over the radio model ([`crate::radio::Links`]).

mod grid;
pub mod protocol;
mod search;

pub use grid::Grid;
pub use search::Network;
