//! `mean`, `align` and their per-group forms on the GPU at the edges: antipodal rows, zero
//! weights, extreme norms, a single pair, two pairs, scipy's primary vector, empty inputs; bad
//! rows refused with the CPU engine's own error; rows outside the sums' range handed to it; and
//! the command's `mean` and `align` under `--backend gpu`.

use glam::{DQuat, Quat, Vec3};
use quatflux::cpu::f32 as c32;
use quatflux::gpu::reductions_on_cpu;

use super::common::angle_between;
use super::devices;
use super::groups::{U, VS_F64, clustered_quats, on_gpu, pairs};

#[test]
fn mean_edges_on_the_gpu() {
    for d in devices() {
        let gpu = &d.small;
        let q = DQuat::from_rotation_x(0.7);
        // Antipodal rows: the rotation itself, not the zero a plain average gives.
        let pair = [q.as_quat(), -q.as_quat()];
        let m = on_gpu(gpu, || gpu.mean(&pair, None).unwrap());
        assert!(angle_between(m.as_dquat(), q) <= VS_F64, "{m}");
        // A row of weight 0 counts for nothing.
        let other = DQuat::from_rotation_y(1.0).as_quat();
        let m = on_gpu(gpu, || {
            gpu.mean(&[q.as_quat(), other], Some(&[1.0, 0.0])).unwrap()
        });
        assert!(angle_between(m.as_dquat(), q) <= VS_F64, "{m}");
        // Huge and tiny norms (the kernel's power-of-two scaling): the same rotation.
        let scaled = [q.as_quat() * 1e18, q.as_quat() * 1e-18];
        let m = on_gpu(gpu, || gpu.mean(&scaled, None).unwrap());
        assert!(angle_between(m.as_dquat(), q) <= VS_F64, "{m}");
        // Empty input: no groups (the CPU engine's answer; nothing is dispatched).
        let (l, m) = gpu.mean_groups(&[], None, &[]).unwrap();
        assert!(l.is_empty() && m.is_empty());
        // Errors: the CPU engine's own, naming the row or the group.
        let qs: Vec<Quat> = clustered_quats(6, 700, 0.5);
        let lab: Vec<i64> = (0..700).map(|i| i % 13).collect();
        let mut bad = qs.clone();
        bad[417] = Quat::from_xyzw(0.0, f32::NAN, 0.0, 1.0);
        bad[600] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        let cpu_err = c32::mean_groups(&bad, None, &lab).unwrap_err().to_string();
        assert!(cpu_err.contains("417"), "{cpu_err}");
        assert_eq!(
            gpu.mean_groups(&bad, None, &lab).unwrap_err().to_string(),
            cpu_err
        );
        let mut bad = qs.clone();
        bad[33] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        let cpu_err = c32::mean(&bad, None).unwrap_err().to_string();
        assert_eq!(gpu.mean(&bad, None).unwrap_err().to_string(), cpu_err);
        let mut w = vec![1.0f32; 700];
        w[250] = -1.0;
        let cpu_err = c32::mean_groups(&qs, Some(&w), &lab)
            .unwrap_err()
            .to_string();
        assert!(cpu_err.contains("250"), "{cpu_err}");
        assert_eq!(
            gpu.mean_groups(&qs, Some(&w), &lab)
                .unwrap_err()
                .to_string(),
            cpu_err
        );
        // A group whose weights sum to 0.
        let w: Vec<f32> = lab
            .iter()
            .map(|&l| if l == 5 { 0.0 } else { 1.0 })
            .collect();
        let err = gpu
            .mean_groups(&qs, Some(&w), &lab)
            .unwrap_err()
            .to_string();
        assert!(err.contains("group 5"), "{err}");
        assert!(gpu.mean(&[], None).is_err());
        assert!(gpu.mean_groups(&qs, None, &lab[1..]).is_err());
    }
}

#[test]
fn align_edges_on_the_gpu() {
    for d in devices() {
        let gpu = &d.small;
        let x = Vec3::X;
        // A single pair: the shortest rotation (the CPU engine's steps on its row).
        let (q, rssd) = gpu.align(&[Vec3::Y], &[x], None).unwrap();
        let want = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        assert!(angle_between(q.as_dquat(), want) <= VS_F64 && rssd < 1e-6);
        // Two pairs: the general case, exact for an exact rotation.
        let rot = DQuat::from_rotation_y(0.5);
        let b = [Vec3::new(1.0, 0.5, 0.0), Vec3::new(0.0, 1.0, 2.0)];
        let a = b.map(|v| (rot * v.as_dvec3()).as_vec3());
        let (q, rssd) = on_gpu(gpu, || gpu.align(&a, &b, None).unwrap());
        assert!(angle_between(q.as_dquat(), rot) <= 4.0 * U, "{q}");
        assert!(rssd < 1e-3, "{rssd}");
        // Groups mixing one pair, an infinite weight and the general case.
        let (ga, gb) = pairs(11, 40, 0.1);
        let labels: Vec<i64> = (0..40).map(|i| if i == 3 { 99 } else { i % 3 }).collect();
        let mut w = vec![1.0f32; 40];
        w[7] = f32::INFINITY; // group 1's primary pair
        w[9] = 0.0;
        let (wl, want, want_rssd) = c32::align_groups(&ga, &gb, Some(&w), &labels).unwrap();
        let (gl, got, rssd) = on_gpu(gpu, || {
            gpu.align_groups(&ga, &gb, Some(&w), &labels).unwrap()
        });
        assert_eq!((gl, wl.clone()), (wl, vec![0, 1, 2, 99]));
        for k in 0..4 {
            assert!(
                angle_between(got[k].as_dquat(), want[k].as_dquat()) <= VS_F64,
                "group {k}"
            );
            assert!((rssd[k] - want_rssd[k]).abs() <= 1e-5 * (1.0 + want_rssd[k]));
        }
        // Empty input.
        let (l, q, r) = gpu.align_groups(&[], &[], None, &[]).unwrap();
        assert!(l.is_empty() && q.is_empty() && r.is_empty());
        assert!(gpu.align(&[], &[], None).is_err());
        // Errors: the CPU engine's own.
        let mut bad = gb.clone();
        bad[21] = Vec3::new(0.0, f32::INFINITY, 0.0);
        let cpu_err = c32::align_groups(&ga, &bad, None, &labels)
            .unwrap_err()
            .to_string();
        assert!(cpu_err.contains("21"), "{cpu_err}");
        assert_eq!(
            gpu.align_groups(&ga, &bad, None, &labels)
                .unwrap_err()
                .to_string(),
            cpu_err
        );
        let mut w = vec![1.0f32; 40];
        w[30] = f32::NAN;
        let cpu_err = c32::align(&ga, &gb, Some(&w)).unwrap_err().to_string();
        assert!(cpu_err.contains("30"), "{cpu_err}");
        assert_eq!(
            gpu.align(&ga, &gb, Some(&w)).unwrap_err().to_string(),
            cpu_err
        );
        w[30] = f32::INFINITY;
        w[31] = f32::INFINITY;
        let cpu_err = c32::align_groups(&ga, &gb, Some(&w), &vec![4; 40])
            .unwrap_err()
            .to_string();
        assert!(cpu_err.contains("one infinite"), "{cpu_err}");
        assert_eq!(
            gpu.align_groups(&ga, &gb, Some(&w), &vec![4; 40])
                .unwrap_err()
                .to_string(),
            cpu_err
        );
        // A pair too large for the df32 sums: the CPU engine decides, the answer is its own.
        let mut big = ga.clone();
        big[5] *= 1e30;
        let before = reductions_on_cpu();
        let got = gpu.align_groups(&big, &gb, None, &labels).unwrap();
        assert_eq!(reductions_on_cpu(), before + 1);
        assert_eq!(got, c32::align_groups(&big, &gb, None, &labels).unwrap());
    }
}

/// The numeric rows of a command's CSV output (header skipped).
fn output_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|line| line.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn the_command_runs_mean_and_align_on_the_gpu_as_on_the_cpu() {
    if devices().is_empty() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("quatflux-gpu-groups-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = format!("{}/tests/data", env!("CARGO_MANIFEST_DIR"));
    let run = |args: &[&str], out: &std::path::Path| {
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_quatflux"))
            .args(args)
            .arg("--out")
            .arg(out)
            .args(["--precision", "f32", "--quiet"])
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .status()
            .unwrap();
        assert!(status.success(), "{args:?}");
        output_rows(out)
    };
    let mean_in = format!("{data}/scipy_mean_in.csv");
    let align_in = format!("{data}/scipy_align_in.csv");
    let mean = |backend: &str| {
        let args = [
            "mean",
            "--quats",
            &mean_in,
            "--groups",
            &mean_in,
            "--backend",
            backend,
        ];
        run(&args, &dir.join(format!("mean_{backend}.csv")))
    };
    let align = |backend: &str| {
        let args = [
            "align",
            "--a",
            &align_in,
            "--b",
            &align_in,
            "--groups",
            &align_in,
            "--backend",
            backend,
        ];
        run(&args, &dir.join(format!("align_{backend}.csv")))
    };
    // The same f32 rows, the same solver: equal up to the sums' rounding (one f32 ulp at most).
    for (gpu, cpu) in [(mean("gpu"), mean("cpu")), (align("gpu"), align("cpu"))] {
        assert_eq!(gpu.len(), cpu.len());
        assert!(!gpu.is_empty());
        for (g, c) in gpu.iter().zip(&cpu) {
            assert_eq!(g[0], c[0], "labels");
            for (x, y) in g.iter().zip(c) {
                assert!((x - y).abs() <= 4.0 * U * (1.0 + y.abs()), "{g:?} vs {c:?}");
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
