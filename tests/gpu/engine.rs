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
    let err = Engine::with_options(Backend::Gpu, none.clone())
        .err()
        .expect("no adapter matches");
    assert!(matches!(err, Error::NoAdapter(_)));
    assert!(
        err.to_string()
            .contains("apt-get install mesa-vulkan-drivers"),
        "{err}"
    );
    // Auto falls back to the CPU engine.
    let auto = Engine::with_options(Backend::Auto, none).unwrap();
    assert!(auto.gpu().is_none() && auto.describe().starts_with("CPU"));
    let cpu = Engine::new(Backend::Cpu).unwrap();
    let q = f32q(&uniform_dquats(1, 300));
    let v = f32v(&gaussian_dvec3s(2, 300));
    let mut a = poison_vec3(300);
    cpu.rotate_each(&q, &v, &mut a).unwrap();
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
        forced.rotate_each(&q, &v, &mut b).unwrap();
        for i in 0..300 {
            assert!(
                (a[i] - b[i]).length() <= 4e-6 * v[i].length().max(1.0),
                "Engine on the GPU, row {i}"
            );
        }
    }
}
