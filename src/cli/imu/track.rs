//! What the IMU pipeline carries from one chunk to the next, and its results as rows.

use glam::{DQuat, DVec3};

/// The last sample of a chunk, prepended to the next chunk so that the trapezoid sums and the
/// orientation continue across it exactly as they would within one chunk.
pub struct ImuCarry {
    /// Its raw inputs (one row per input, as read).
    pub rows: Vec<Vec<f64>>,
    /// The orientation before it (x, y, z, w), for the gyro integration of the overlap.
    pub q_before: [f64; 4],
    /// Its orientation (x, y, z, w), the overlap's given orientation under a filter.
    pub q: [f64; 4],
    /// Its velocity and position.
    pub v: [f64; 3],
    pub p: [f64; 3],
}

/// The running states of the orientation filter across chunks, in the precision of the run.
pub enum Filtering {
    F64(quatflux::filter::FilterState<DQuat, DVec3>),
    F32(quatflux::filter::FilterState<glam::Quat, glam::Vec3>),
}

/// A track as rows of f64: q (x, y, z, w), a, v, p, then m (zero without a magnetometer).
pub fn track_rows<Q: Copy, V: Copy>(
    t: &quatflux::imu::ImuTrack<Q, V>,
    q: impl Fn(Q) -> [f64; 4],
    v: impl Fn(V) -> [f64; 3],
) -> Vec<[f64; 17]> {
    (0..t.orientation.len())
        .map(|k| {
            let mut r = [0.0; 17];
            r[..4].copy_from_slice(&q(t.orientation[k]));
            r[4..7].copy_from_slice(&v(t.accel[k]));
            r[7..10].copy_from_slice(&v(t.velocity[k]));
            r[10..13].copy_from_slice(&v(t.position[k]));
            if let Some(m) = &t.mag {
                r[13..16].copy_from_slice(&v(m[k]));
            }
            r
        })
        .collect()
}
