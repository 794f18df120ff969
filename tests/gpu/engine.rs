//! `Engine`: one API over both engines, and the error without an adapter.

use crate::common::{gaussian_dvec3s, uniform_dquats};
use crate::{devices, f32q, f32v, poison_vec3};
use quatflux::Error;
use quatflux::gpu::GpuOptions;

#[test]
fn one_api_over_both_engines_and_a_clear_error_without_an_adapter() {
    use quatflux::{Backend, Engine};
    let none = GpuOptions {
        adapter_name: Some("no-such-adapter".into()),
        ..Default::default()
    };
    let err = Engine::with_options(Backend::Gpu, none.clone()).expect_err("no adapter matches");
    assert!(matches!(err, Error::NoAdapter(_)));
    assert!(
        err.to_string()
            .contains("apt-get install mesa-vulkan-drivers"),
        "{err}"
    );
    // Auto falls back to the CPU engine.
    let auto = Engine::with_options(Backend::Auto, none).unwrap();
    assert!(auto.gpu().is_none() && auto.describe().starts_with("CPU"));
    // The library never prints: the reason and the choice are notes for the front-end.
    assert_eq!(auto.notes().len(), 2, "{:?}", auto.notes());
    assert!(
        auto.notes()[0].starts_with("no GPU adapter"),
        "{:?}",
        auto.notes()
    );
    assert_eq!(auto.notes()[1], auto.describe());
    assert!(!auto.f32().on_gpu());
    let cpu = Engine::new(Backend::Cpu).unwrap();
    assert_eq!(cpu.notes(), [cpu.describe()]);
    let q = f32q(&uniform_dquats(1, 300));
    let v = f32v(&gaussian_dvec3s(2, 300));
    let mut a = poison_vec3(300);
    cpu.f32().rotate_each(&q, &v, &mut a).unwrap();
    // The f64 facade is the f64 CPU engine.
    let (q64, v64) = (uniform_dquats(1, 300), gaussian_dvec3s(2, 300));
    let mut want = vec![glam::DVec3::ZERO; 300];
    let mut got = vec![glam::DVec3::NAN; 300];
    quatflux::cpu::f64::rotate_each(&q64, &v64, &mut want).unwrap();
    cpu.f64().rotate_each(&q64, &v64, &mut got).unwrap();
    assert_eq!(got, want);
    for d in devices() {
        // The same call on the GPU, through the same API.
        let mut b = poison_vec3(300);
        let gpu = &d.full;
        gpu.rotate_each(&q, &v, &mut b).unwrap();
        for i in 0..300 {
            assert!(
                (a[i] - b[i]).length() <= 4e-6 * v[i].length().max(1.0),
                "{} row {i}",
                gpu.adapter()
            );
        }
    }
    // Auto takes a real GPU, and leaves a software adapter for the faster CPU engine.
    let real = devices()
        .iter()
        .any(|d| d.full.adapter().device_type != quatflux::gpu::wgpu::DeviceType::Cpu);
    let auto = Engine::new(Backend::Auto).unwrap();
    assert_eq!(auto.gpu().is_some(), real, "{}", auto.describe());
    if !devices().is_empty() {
        let forced = Engine::new(Backend::Gpu).unwrap();
        assert!(
            forced.describe().starts_with("GPU"),
            "{}",
            forced.describe()
        );
        let mut b = poison_vec3(300);
        assert!(forced.f32().on_gpu());
        forced.f32().rotate_each(&q, &v, &mut b).unwrap();
        for i in 0..300 {
            assert!(
                (a[i] - b[i]).length() <= 4e-6 * v[i].length().max(1.0),
                "Engine on the GPU, row {i}"
            );
        }
    }
}

#[test]
fn the_f32_facade_runs_integration_and_the_pooled_imu_pipeline_on_each_adapter() {
    use quatflux::imu::{ImuConfig, ImuTrack, Orientation};
    use quatflux::{Backend, Engine, Frame};
    let cpu = Engine::new(Backend::Cpu).unwrap();
    // Sizes that shrink then grow, so the pooled IMU buffers are reused and then rebuilt.
    for &n in &[5000usize, 300, 20_000] {
        let gyro = f32v(&gaussian_dvec3s(3, n));
        let gyro: Vec<glam::Vec3> = gyro.iter().map(|g| *g * 0.3).collect();
        let accel: Vec<glam::Vec3> = f32v(&gaussian_dvec3s(4, n))
            .iter()
            .map(|a| *a * 0.1 + glam::Vec3::new(0.0, 0.0, 9.8))
            .collect();
        let cfg = ImuConfig {
            dt: 0.005,
            ..Default::default()
        };
        let mut want_q = vec![glam::Quat::NAN; n];
        cpu.f32()
            .integrate_gyro(&gyro, 0.005, glam::Quat::IDENTITY, Frame::Body, &mut want_q)
            .unwrap();
        let mut want = ImuTrack::default();
        cpu.f32()
            .imu(Orientation::Gyro, &gyro, &accel, None, &cfg, &mut want)
            .unwrap();
        for d in devices() {
            let engine = &d.full;
            let mut got_q = vec![glam::Quat::NAN; n];
            engine
                .integrate_gyro(&gyro, 0.005, glam::Quat::IDENTITY, Frame::Body, &mut got_q)
                .unwrap();
            // Scans of n ≤ 20,000 steps of ≤ 1 rad/s·5 ms in f32: products agree within 1e-4.
            for i in 0..n {
                let e = (got_q[i] - want_q[i])
                    .length()
                    .min((got_q[i] + want_q[i]).length());
                assert!(e < 1e-4, "{} n {n} row {i}: {e}", engine.adapter());
            }
            // A track left by the previous size: the pool and the resize must not leak rows.
            let mut got = ImuTrack {
                orientation: vec![glam::Quat::NAN; 7],
                ..Default::default()
            };
            engine
                .imu_into(Orientation::Gyro, &gyro, &accel, None, &cfg, &mut got)
                .unwrap();
            assert_eq!(got.position.len(), n, "{}", engine.adapter());
            assert_eq!(got.orientation.len(), n, "{}", engine.adapter());
            let scale = want
                .position
                .iter()
                .map(|p| p.length())
                .fold(1.0f32, f32::max);
            for i in 0..n {
                let e = (got.position[i] - want.position[i]).length();
                // The GPU sums in f32 trees: within 2e-4 of the largest position.
                assert!(
                    e <= 2e-4 * scale,
                    "{} n {n} row {i}: {e} of {scale}",
                    engine.adapter()
                );
            }
        }
    }
}

#[test]
fn the_library_streams_run_on_the_gpu_facade_as_one_call_does() {
    use quatflux::gpu::{Gpu, GpuOptions};
    use quatflux::imu::{self, ImuConfig, ImuTrack, Orientation, StreamOrientation};
    use quatflux::{Engine, Frame};
    let n = 3000;
    let gyro: Vec<glam::Vec3> = (0..n)
        .map(|i| glam::Vec3::new(0.3 * (i as f32 * 1e-2).sin(), 0.2, -0.1))
        .collect();
    let accel: Vec<glam::Vec3> = (0..n)
        .map(|i| glam::Vec3::new(0.2 * (i as f32 * 2e-2).cos(), 0.1, 9.8))
        .collect();
    let cfg = ImuConfig {
        dt: 0.01,
        ..Default::default()
    };
    let options = GpuOptions::default();
    let adapters = Gpu::adapters(&options);
    assert_eq!(
        adapters.len(),
        devices().len(),
        "every adapter the tests use"
    );
    for adapter in adapters {
        let engine = Engine::from_gpu(Gpu::from_adapter(adapter, options.clone()).unwrap());
        assert!(engine.f32().on_gpu());
        let what = engine.describe();
        let mut want = ImuTrack::default();
        engine
            .f32()
            .imu(Orientation::Gyro, &gyro, &accel, None, &cfg, &mut want)
            .unwrap();
        let mut stream = imu::f32::ImuStream::new(cfg, StreamOrientation::Gyro).unwrap();
        let mut positions = Vec::new();
        for (g, a) in gyro.chunks(701).zip(accel.chunks(701)) {
            let rows = stream.push(engine.f32(), g, a, None, None).unwrap();
            positions.extend_from_slice(rows.position);
        }
        assert_eq!(positions.len(), n, "{what}");
        // Chunks of 701 against one call, both f32 trees on the device: within 1e-4 of the
        // largest position (30 s of a slowly turning, accelerating sensor, |p| ≲ 10 m).
        let scale = want
            .position
            .iter()
            .map(|p| p.length())
            .fold(1.0f32, f32::max);
        for (i, (g, w)) in positions.iter().zip(&want.position).enumerate() {
            assert!(
                (*g - *w).length() <= 1e-4 * scale,
                "{what} row {i}: {g} vs {w}"
            );
        }
        let mut q = vec![glam::Quat::NAN; n];
        let mut want_q = vec![glam::Quat::NAN; n];
        engine
            .f32()
            .integrate_gyro(&gyro, 0.01, glam::Quat::IDENTITY, Frame::Body, &mut want_q)
            .unwrap();
        let mut gs = imu::f32::GyroStream::new(glam::Quat::IDENTITY, 0.01, Frame::Body).unwrap();
        for (g, o) in gyro.chunks(701).zip(q.chunks_mut(701)) {
            gs.push(engine.f32(), g, o).unwrap();
        }
        for i in 0..n {
            let e = (q[i] - want_q[i]).length().min((q[i] + want_q[i]).length());
            assert!(e < 1e-5, "{what} row {i}: {e}");
        }
    }
}

#[test]
fn a_hardware_gpu_requirement_refuses_a_software_adapter_and_says_how_to_get_one() {
    use quatflux::{Backend, Engine};
    if devices().is_empty() {
        return;
    }
    let hardware = GpuOptions {
        hardware_only: Some(true),
        ..Default::default()
    };
    let all_software = devices()
        .iter()
        .all(|d| d.full.adapter().device_type == quatflux::gpu::wgpu::DeviceType::Cpu);
    match Engine::with_options(Backend::Gpu, hardware.clone()) {
        Err(e) => {
            assert!(all_software, "a hardware adapter exists, yet: {e}");
            let text = e.to_string();
            assert!(matches!(e, Error::NoAdapter(_)), "{e}");
            assert!(
                text.contains("runs on the CPU") && text.contains("icd.d"),
                "{text}"
            );
        }
        Ok(engine) => {
            assert!(
                !all_software,
                "a software adapter was taken: {}",
                engine.describe()
            );
            let gpu = engine.gpu().expect("a GPU engine");
            assert_ne!(
                gpu.adapter().device_type,
                quatflux::gpu::wgpu::DeviceType::Cpu
            );
        }
    }
    // Auto passes over a software adapter anyway; the requirement changes nothing there.
    let auto = Engine::with_options(Backend::Auto, hardware).unwrap();
    if all_software {
        assert!(auto.gpu().is_none());
    }
    // The adapter's kind is named in words wherever it is shown.
    for d in devices() {
        let shown = d.full.adapter().to_string();
        let kind = quatflux::gpu::device_kind(d.full.adapter().device_type);
        assert!(shown.contains(kind), "{shown}");
    }
}
