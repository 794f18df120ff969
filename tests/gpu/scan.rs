//! The prefix product (reduce, scan the partials, sweep down) against the f64 sequential chain.

use crate::common::angle_between;
use crate::{devices, f32q, f32v, poison_quat, smooth_rates};
use glam::{DQuat, Quat, Vec3};
use quatflux::Error;
use quatflux::cpu::f64 as c64;

#[test]
fn prefix_product_matches_the_f64_sequential_chain_across_blocks_and_chunks() {
    use quatflux::Frame;
    const BLOCK: usize = 4096;
    for d in devices() {
        for (gpu, sizes) in [
            (
                &d.small,
                &[0, 1, 2, 255, 256, 257, 999, 1000, 1001, 3 * 1000 + 17][..],
            ),
            (
                &d.full,
                &[BLOCK - 1, BLOCK, BLOCK + 1, 5 * BLOCK + 3, 100_000][..],
            ),
        ] {
            for &n in sizes {
                for frame in [Frame::Body, Frame::World] {
                    let w = smooth_rates(n, n as u64);
                    let dt = 0.005;
                    let mut dq = vec![DQuat::IDENTITY; n];
                    c64::gyro_to_delta(&w, dt, &mut dq).unwrap();
                    let initial = DQuat::from_rotation_x(0.4);
                    let mut want = vec![DQuat::IDENTITY; n];
                    c64::prefix_product_sequential(&dq, initial, frame, &mut want).unwrap();
                    let mut got = poison_quat(n);
                    gpu.prefix_product(&f32q(&dq), initial.as_quat(), frame, &mut got)
                        .unwrap();
                    let mut fused = poison_quat(n);
                    gpu.integrate_gyro(&f32v(&w), dt as f32, initial.as_quat(), frame, &mut fused)
                        .unwrap();
                    for k in 0..n {
                        // f32 rounding: a tree of products grows like log n, plus the inputs' own rounding.
                        let bound = 2e-6 + 1e-7 * ((k + 1) as f64).sqrt();
                        let e1 = angle_between(got[k].as_dquat(), want[k]);
                        let e2 = angle_between(fused[k].as_dquat(), want[k]);
                        assert!(
                            e1 <= bound && e2 <= bound,
                            "{} {frame:?} n={n} row {k}: {e1:e} / {e2:e} > {bound:e}",
                            gpu.adapter()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn prefix_product_is_deterministic_and_refuses_bad_rows() {
    use quatflux::Frame;
    for d in devices() {
        let n = 30_000;
        let w = f32v(&smooth_rates(n, 3));
        let (mut a, mut b) = (poison_quat(n), poison_quat(n));
        d.full
            .integrate_gyro(&w, 0.005, Quat::IDENTITY, Frame::Body, &mut a)
            .unwrap();
        d.full
            .integrate_gyro(&w, 0.005, Quat::IDENTITY, Frame::Body, &mut b)
            .unwrap();
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| x.to_array().map(f32::to_bits) == y.to_array().map(f32::to_bits)),
            "bit-identical"
        );
        let mut bad = w.clone();
        bad[2345] = Vec3::new(f32::NAN, 0.0, 0.0);
        assert_eq!(
            d.small
                .integrate_gyro(&bad, 0.005, Quat::IDENTITY, Frame::Body, &mut a)
                .unwrap_err(),
            Error::NonFinite {
                field: "gyro",
                row: 2345
            }
        );
        let mut dq = vec![Quat::IDENTITY; n];
        dq[12_000] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        assert_eq!(
            d.small
                .prefix_product(&dq, Quat::IDENTITY, Frame::World, &mut a)
                .unwrap_err(),
            Error::ZeroNorm {
                field: "increments",
                row: 12_000
            }
        );
        let zero = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        assert_eq!(
            d.full
                .prefix_product(&dq[..10], zero, Frame::Body, &mut a[..10])
                .unwrap_err(),
            Error::ZeroNorm {
                field: "initial",
                row: 0
            }
        );
    }
}

#[test]
fn the_subgroup_block_scan_is_valid_wgsl_for_naga() {
    // The variant a device with subgroups builds (lavapipe runs it in the tests above, llvmpipe's
    // GL the portable one); naga checks it here whatever the adapters.
    use quatflux::gpu::{Kernel, Prelude};
    for &kernel in Kernel::ALL.iter().filter(|k| k.prelude() == Prelude::Scan) {
        let source = kernel.module_source_for(true);
        assert!(source.contains("subgroupShuffleUp"), "{}", kernel.file());
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}: {}", kernel.file(), e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::SUBGROUP,
        )
        .subgroup_stages(naga::valid::ShaderStages::COMPUTE)
        .subgroup_operations(naga::valid::SubgroupOperationSet::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {}", kernel.file(), e.emit_to_string(&source)));
    }
}
