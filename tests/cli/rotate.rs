//! `quatflux rotate` on CSV: the seed example, the inverse, every backend.

use std::path::{Path, PathBuf};

use crate::{bin, close, dir, only, p, run, table, write};

/// The seed example's vectors, and what a quarter turn about (2, 1, 2)/3 makes of them:
/// R·v = n × v + n (n · v) for a quarter turn about the unit axis n.
const SEED_VECTORS: &str = "x,y,z\n1,-1,3\n2,0,0\n";
const SEED_ROTATED: [[f64; 3]; 2] = [
    [29.0 / 9.0, -5.0 / 9.0, 5.0 / 9.0],
    [8.0 / 9.0, 16.0 / 9.0, 2.0 / 9.0],
];

/// The seed example's quaternion, a quarter turn about (2, 1, 2)/3, as a one-row CSV in `d`.
fn seed_quat(d: &Path) -> PathBuf {
    let s = (std::f64::consts::PI / 4.0).sin();
    write(
        &d.join("q.csv"),
        &format!(
            "qx,qy,qz,qw\n{},{},{},{s}\n",
            2.0 / 3.0 * s,
            s / 3.0,
            2.0 / 3.0 * s
        ),
    )
}

/// Every row of `path` within `tol` of [`SEED_ROTATED`], and no other row.
fn assert_seed_rotated(path: &Path, tol: f64, what: &str) {
    let (_, rows) = table(path);
    assert_eq!(rows.len(), SEED_ROTATED.len(), "{what}: rows");
    for (i, (row, want)) in rows.iter().zip(SEED_ROTATED).enumerate() {
        let err = row
            .iter()
            .zip(want)
            .map(|(g, w)| (g - w).abs())
            .fold(0.0, f64::max);
        assert!(
            row.len() == 3 && err <= tol,
            "{what} row {i}: {row:?} vs {want:?}"
        );
    }
}

#[test]
fn rotate_answers_the_seed_example_and_inverts() {
    let d = dir("rotate");
    let q = seed_quat(&d);
    let v = write(&d.join("v.csv"), SEED_VECTORS);
    let out = d.join("out.csv");
    // One quaternion for two vectors: rotate_all.
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = table(&out);
    assert_eq!(header, "x,y,z");
    close(&rows[0], &SEED_ROTATED[0], 1e-14);
    assert_seed_rotated(&out, 1e-14, "rotate f64");
    // And back with --inverse, in f32.
    let back = d.join("back.csv");
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&out),
        "--out",
        p(&back),
        "--inverse",
        "--precision",
        "f32",
    ]);
    assert!(o.status.success());
    let (_, rows) = table(&back);
    close(&rows[0], &[1.0, -1.0, 3.0], 1e-5);
    close(&rows[1], &[2.0, 0.0, 0.0], 1e-5);
}

#[test]
fn fsync_writes_the_same_output_and_leaves_no_temporary_file() {
    let d = dir("fsync");
    let q = seed_quat(&d);
    let v = write(&d.join("v.csv"), SEED_VECTORS);
    let (plain, durable) = (d.join("plain.csv"), d.join("durable.csv"));
    for (out, extra) in [(&plain, None), (&durable, Some("--fsync"))] {
        let mut args = vec![
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(out),
        ];
        args.extend(extra);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&durable).unwrap()
    );
    assert_seed_rotated(&durable, 1e-14, "rotate --fsync");
    only(&d, &["q.csv", "v.csv", "plain.csv", "durable.csv"]);
}

#[test]
fn backend_choice_gpu_and_cpu_give_the_same_rotation() {
    let d = dir("backend");
    let q = seed_quat(&d);
    let v = write(&d.join("v.csv"), SEED_VECTORS);
    for backend in ["cpu", "auto", "gpu"] {
        let out = d.join(format!("out_{backend}.csv"));
        let o = bin()
            .args([
                "rotate",
                "--quats",
                p(&q),
                "--vectors",
                p(&v),
                "--out",
                p(&out),
                "--precision",
                "f32",
                "--backend",
                backend,
            ])
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        if backend == "gpu" && !o.status.success() && err.contains("no GPU adapter") {
            assert!(
                std::env::var("QUATFLUX_REQUIRE_GPU").as_deref() != Ok("1"),
                "QUATFLUX_REQUIRE_GPU=1: {err}"
            );
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "*** SKIPPED: --backend gpu, no GPU adapter ***"
            );
            continue;
        }
        assert!(o.status.success(), "--backend {backend}: {err}");
        if backend == "gpu" {
            assert!(
                err.contains("quatflux: GPU: "),
                "the adapter is reported: {err}"
            );
        }
        assert_seed_rotated(&out, 2e-6, &format!("--backend {backend}"));
    }
    // f64 has no GPU kernels: asking for both is a clear error.
    let o = run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&d.join("x.csv")),
        "--backend",
        "gpu",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--precision f64 runs on the CPU engine"));
}

#[test]
fn no_driver_noise_on_stderr_without_a_runtime_folder() {
    // --backend gpu makes the command open an adapter (a 1-row job under the default backend no
    // longer looks for one); without XDG_RUNTIME_DIR, Mesa's loader would complain on stderr
    // unless the command gives it a folder.
    let d = dir("runtime");
    let (q, v) = (d.join("q.npy"), d.join("v.npy"));
    crate::write_npy(
        &q,
        "<f4",
        "(1, 4)",
        &crate::f32_bytes(&[0.0, 0.0, 0.0, 1.0]),
    );
    crate::write_npy(&v, "<f4", "(1, 3)", &crate::f32_bytes(&[1.0, 2.0, 3.0]));
    let out = d.join("out.npy");
    let o = bin()
        .args([
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--backend",
            "gpu",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("XDG_RUNTIME_DIR"), "driver noise: {err}");
    // Every line on stderr is the command's own.
    assert!(err.lines().all(|l| l.starts_with("quatflux: ")), "{err}");
    let o = bin()
        .args([
            "--quiet",
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--backend",
            "gpu",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "",
        "--quiet prints nothing"
    );
}
