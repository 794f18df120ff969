//! The IMU pipeline's pooled device buffers and bind groups (`gpu/imu.rs` drives them): built
//! once for chunks of up to `chunk` samples and kept in the context, so a call that fits them
//! builds nothing.

use super::Gpu;
use super::kernels::Params;

/// The IMU pipeline's device buffers and bind groups, kept and reused across calls (rebuilt
/// only when a call needs larger chunks).
pub(super) struct ImuBuffers {
    pub(super) chunk: usize,
    /// Whether `steps` holds `chunk` steps (else it is a 16-byte placeholder for the binding).
    pub(super) stepped: bool,
    pub(super) gyro: wgpu::Buffer,
    pub(super) accel: wgpu::Buffer,
    pub(super) mag: wgpu::Buffer,
    pub(super) q: wgpu::Buffer,
    pub(super) a: wgpu::Buffer,
    pub(super) v: wgpu::Buffer,
    pub(super) p: wgpu::Buffer,
    pub(super) m: wgpu::Buffer,
    pub(super) steps: wgpu::Buffer,
    /// Bound in the scan and sum groups only; kept here so the pool's ownership of it is plain.
    pub(super) _partials: wgpu::Buffer,
    pub(super) carry_q: wgpu::Buffer,
    pub(super) carry_sum: wgpu::Buffer,
    pub(super) status: wgpu::Buffer,
    pub(super) params: Vec<wgpu::Buffer>,
    /// Two, alternating: chunk k + 1 is copied into one while chunk k is read out of the other.
    pub(super) readbacks: [wgpu::Buffer; 2],
    pub(super) scan_group: wgpu::BindGroup,
    pub(super) accel_group: wgpu::BindGroup,
    pub(super) mag_group: wgpu::BindGroup,
    pub(super) v_group: wgpu::BindGroup,
    pub(super) p_group: wgpu::BindGroup,
}

impl Gpu {
    /// Buffers and bind groups for chunks of up to `chunk` samples; `stepped`: with room for one
    /// time step per sample.
    pub(super) fn imu_buffers(&self, chunk: usize, stepped: bool) -> ImuBuffers {
        let storage = |label, size: u64| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let uniform = |label| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<Params>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let c = chunk as u64;
        let (gyro_buf, accel_buf, mag_buf) = (
            storage("imu gyro", 12 * c),
            storage("imu accel", 12 * c),
            storage("imu mag", 12 * c),
        );
        let (q_buf, a_buf, v_buf, p_buf, m_buf) = (
            storage("imu q", 32 * c),
            storage("imu a", 12 * c),
            storage("imu v", 12 * c),
            storage("imu p", 12 * c),
            storage("imu m", 12 * c),
        );
        let steps = storage(
            "imu steps",
            if stepped {
                super::scan::STEP_BYTES * c
            } else {
                16
            },
        );
        // df32 pairs: two vec4 per block total, per carried orientation, per carried sum.
        let partials = storage("imu partials", 32 * super::scan::MAX_BLOCKS as u64);
        let (carry_q, carry_sum, status) = (
            storage("imu carry q", 32),
            storage("imu carry sums", 16 * 16),
            storage("imu status", 16),
        );
        let params: Vec<wgpu::Buffer> = (0..5).map(|_| uniform("imu params")).collect();
        let readbacks = std::array::from_fn(|_| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("imu readback"),
                size: 16 + 80 * c,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        });
        let group = |layout: &wgpu::BindGroupLayout, buffers: &[(u32, &wgpu::Buffer)]| {
            let entries: Vec<wgpu::BindGroupEntry<'_>> = buffers
                .iter()
                .map(|(binding, b)| wgpu::BindGroupEntry {
                    binding: *binding,
                    resource: b.as_entire_binding(),
                })
                .collect();
            self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("imu"),
                layout,
                entries: &entries,
            })
        };
        let scan_group = group(
            &self.scan_layout,
            &[
                (0, &params[0]),
                (1, &gyro_buf),
                (2, &partials),
                (3, &q_buf),
                (4, &status),
                (5, &carry_q),
                (6, &steps),
            ],
        );
        let accel_group = group(
            &self.layout,
            &[
                (0, &params[1]),
                (1, &accel_buf),
                (2, &q_buf),
                (3, &a_buf),
                (4, &status),
            ],
        );
        let mag_group = group(
            &self.layout,
            &[
                (0, &params[2]),
                (1, &mag_buf),
                (2, &q_buf),
                (3, &m_buf),
                (4, &status),
            ],
        );
        let v_group = group(
            &self.scan_layout,
            &[
                (0, &params[3]),
                (1, &a_buf),
                (2, &partials),
                (3, &v_buf),
                (4, &status),
                (5, &carry_sum),
                (6, &steps),
            ],
        );
        let p_group = group(
            &self.scan_layout,
            &[
                (0, &params[4]),
                (1, &v_buf),
                (2, &partials),
                (3, &p_buf),
                (4, &status),
                (5, &carry_sum),
                (6, &steps),
            ],
        );

        ImuBuffers {
            chunk,
            stepped,
            gyro: gyro_buf,
            accel: accel_buf,
            mag: mag_buf,
            q: q_buf,
            a: a_buf,
            v: v_buf,
            p: p_buf,
            m: m_buf,
            steps,
            _partials: partials,
            carry_q,
            carry_sum,
            status,
            params,
            readbacks,
            scan_group,
            accel_group,
            mag_group,
            v_group,
            p_group,
        }
    }
}
