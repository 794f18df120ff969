//! `Gpu::slerp` against the CPU engine (f64) and scipy 1.17.1's answers, on every adapter found
//! (lavapipe, llvmpipe, a real GPU), across chunk boundaries, with the CPU engine's refusals.
//!
//! Without an adapter each test prints SKIPPED and passes, unless QUATFLUX_REQUIRE_GPU=1 (CI).
//! Output buffers are poisoned (NaN) before every dispatch, so an unwritten element fails.

mod common;

use std::sync::OnceLock;

use common::quat_diff_up_to_sign;
use glam::{DQuat, Quat};
use quatflux::cpu::f64 as c64;
use quatflux::gpu::{Gpu, GpuOptions};

/// Each adapter twice: chunks as large as it allows, and chunks of 1,000 rows.
fn devices() -> &'static [(Gpu, Gpu)] {
    static DEVICES: OnceLock<Vec<(Gpu, Gpu)>> = OnceLock::new();
    DEVICES.get_or_init(|| {
        let base = GpuOptions {
            poison_outputs: true,
            ..Default::default()
        };
        let mut found = Vec::new();
        for adapter in Gpu::adapters(&base) {
            let info = adapter.get_info();
            let full = Gpu::from_adapter(adapter, base.clone()).unwrap();
            let again = Gpu::adapters(&base).into_iter().find(|a| {
                let i = a.get_info();
                i.name == info.name && i.backend == info.backend
            });
            let small = GpuOptions {
                chunk_rows: Some(1000),
                ..base.clone()
            };
            let small = Gpu::from_adapter(again.unwrap(), small).unwrap();
            eprintln!("GPU slerp tests run on: {}", full.adapter());
            found.push((full, small));
        }
        if found.is_empty() {
            let require = std::env::var("QUATFLUX_REQUIRE_GPU").is_ok_and(|v| v == "1");
            assert!(
                !require,
                "QUATFLUX_REQUIRE_GPU=1 but no GPU adapter was found"
            );
            eprintln!("\n*** SKIPPED: no GPU adapter found; the GPU slerp tests did not run ***\n");
        }
        found
    })
}

fn rows(name: &str) -> Vec<Vec<f64>> {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn gpu_slerp_matches_scipy_within_f32() {
    for case in 0..3 {
        let keys_rows: Vec<_> = rows("scipy_slerp_keys.csv")
            .into_iter()
            .filter(|r| r[0] == case as f64)
            .collect();
        let at_rows: Vec<_> = rows("scipy_slerp_at.csv")
            .into_iter()
            .filter(|r| r[0] == case as f64)
            .collect();
        let times: Vec<f64> = keys_rows.iter().map(|r| r[1]).collect();
        let keys: Vec<Quat> = keys_rows
            .iter()
            .map(|r| DQuat::from_xyzw(r[2], r[3], r[4], r[5]).as_quat())
            .collect();
        let at: Vec<f64> = at_rows.iter().map(|r| r[1]).collect();
        for (full, small) in devices() {
            for gpu in [full, small] {
                let mut out = vec![Quat::IDENTITY; at.len()];
                gpu.slerp(&times, &keys, &at, false, &mut out).unwrap();
                for (o, r) in out.iter().zip(&at_rows) {
                    let want = DQuat::from_xyzw(r[2], r[3], r[4], r[5]);
                    let d = quat_diff_up_to_sign(o.as_dquat(), want);
                    assert!(
                        d <= 2e-6,
                        "{} case {case} t={}: {o} vs scipy {want} ({d:e})",
                        gpu.adapter(),
                        r[1]
                    );
                }
            }
        }
    }
}

#[test]
fn gpu_slerp_agrees_with_the_cpu_at_the_edges_of_workgroups_and_chunks() {
    let keys64 = common::uniform_dquats(21, 300);
    let keys: Vec<Quat> = keys64.iter().map(|q| q.as_quat()).collect();
    let times: Vec<f64> = (0..300)
        .map(|k| 1.0e3 + k as f64 * 0.013 + (k % 7) as f64 * 1e-3)
        .collect();
    let (first, last) = (times[0], times[299]);
    for n in [0usize, 1, 255, 256, 257, 2500] {
        // Unsorted, with every key time and both ends among them.
        let mut at: Vec<f64> = (0..n)
            .map(|i| first + (last - first) * ((i * 7919) % n.max(1)) as f64 / n.max(1) as f64)
            .collect();
        for (i, t) in at.iter_mut().enumerate().take(n.min(300)) {
            *t = times[i];
        }
        if n > 1 {
            at[n - 1] = last;
        }
        let mut want = vec![DQuat::IDENTITY; n];
        c64::slerp(&times, &keys64, &at, false, &mut want).unwrap();
        for (full, small) in devices() {
            for gpu in [full, small] {
                let mut out = vec![Quat::IDENTITY; n];
                gpu.slerp(&times, &keys, &at, false, &mut out).unwrap();
                for i in 0..n {
                    let d = quat_diff_up_to_sign(out[i].as_dquat(), want[i]);
                    assert!(
                        d <= 2e-6,
                        "{} n={n} row {i} t={}: {} vs {} ({d:e})",
                        gpu.adapter(),
                        at[i],
                        out[i],
                        want[i]
                    );
                }
                // At a key time: the key itself (made unit), or its negation (the last row of
                // a short run is the last key's time instead).
                for i in (0..n.min(300)).filter(|&i| i + 1 < n || n > 300) {
                    let key = keys[i].normalize();
                    assert!(
                        out[i] == key || out[i] == -key,
                        "{} key {i}: {} vs {key}",
                        gpu.adapter(),
                        out[i]
                    );
                }
            }
        }
    }
}

#[test]
fn gpu_slerp_refuses_and_clamps_as_the_cpu() {
    let keys = [Quat::IDENTITY, Quat::from_rotation_z(1.0)];
    for (gpu, _) in devices() {
        let mut out = [Quat::IDENTITY; 3];
        let err = gpu
            .slerp(&[0.0, 1.0], &keys, &[0.5, 0.7, 1.5], false, &mut out)
            .unwrap_err();
        let cpu = quatflux::cpu::f32::slerp(&[0.0, 1.0], &keys, &[0.5, 0.7, 1.5], false, &mut out)
            .unwrap_err();
        assert_eq!(err.to_string(), cpu.to_string());
        let err = gpu
            .slerp(&[0.0, 0.0], &keys, &[0.5], false, &mut out[..1])
            .unwrap_err();
        assert!(err.to_string().contains("row 1"), "{err}");
        gpu.slerp(&[0.0, 1.0], &keys, &[-1.0, 0.5, 9.0], true, &mut out)
            .unwrap();
        assert_eq!(out[0], Quat::IDENTITY);
        assert!(quat_diff_up_to_sign(out[1].as_dquat(), DQuat::from_rotation_z(0.5)) < 2e-6);
        assert!(out[2] == keys[1] || out[2] == -keys[1]);
    }
}
