//! Edge rows (identity, exact half turns, 1e-8 rad, pitch exactly ±90°, non-unit quaternions),
//! sizes at the chunk and scan-block boundaries, and bad input that must be refused by row.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod rows;
mod sizes;
