//! Every subcommand that runs on the f32 engine gives, with `--backend gpu`, what the CPU engine
//! gives (within f32 rounding and the GPU's trigonometry), and `--on-invalid` keeps its rows in
//! place across chunks with scalar-first quaternions.

use std::path::Path;

use crate::{bin, csv, dir, max_diff, p, run_cpu, write};

/// Runs the command on `backend` in f32; `None` when there is no GPU adapter (SKIPPED loudly,
/// or a failure under QUATFLUX_REQUIRE_GPU=1).
fn run_on(backend: &str, args: &[&str]) -> Option<()> {
    let o = bin()
        .args(args)
        .args(["--precision", "f32", "--backend", backend])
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
        return None;
    }
    assert!(o.status.success(), "--backend {backend} {args:?}: {err}");
    Some(())
}

fn quats_csv(path: &Path, n: usize, phase: f64) -> String {
    let mut text = String::from("qx,qy,qz,qw\n");
    for i in 0..n {
        let a = i as f64 * 0.37 + phase;
        text += &format!(
            "{},{},{},{}\n",
            a.sin(),
            (2.0 * a).cos(),
            0.3 * a.cos(),
            1.0 + 0.1 * a
        );
    }
    write(path, &text);
    p(path).to_string()
}

#[test]
fn every_f32_subcommand_on_the_gpu_matches_the_cpu_engine() {
    let d = dir("backends");
    let n = 600;
    let a = quats_csv(&d.join("a.csv"), n, 0.0);
    let b = quats_csv(&d.join("b.csv"), n, 1.0);
    let mut gyro = String::from("gx,gy,gz\n");
    let mut log = String::from("t,gx,gy,gz,ax,ay,az\n");
    let mut chains = String::new();
    for i in 0..n {
        let t = i as f64 * 0.01;
        gyro += &format!("{},{},{}\n", 0.3 * t.sin(), 0.2, -0.1 * t.cos());
        log += &format!(
            "{t},{},{},{},{},0.1,9.8\n",
            0.3 * t.sin(),
            0.2,
            -0.1,
            0.2 * t.cos()
        );
        chains += &format!("{},{},{},{},0.1,0.2,0.3,0.9\n", t.sin(), 0.2, 0.3, 1.0);
    }
    let g = write(&d.join("g.csv"), &gyro);
    let l = write(&d.join("log.csv"), &log);
    let c = write(
        &d.join("c.csv"),
        &format!("q0x,q0y,q0z,q0w,q1x,q1y,q1z,q1w\n{chains}"),
    );
    // (name, arguments before --out, tolerance on the largest value difference)
    let cases: Vec<(&str, Vec<String>, f64)> = vec![
        (
            "compose",
            vec![
                "compose".into(),
                "--left".into(),
                a.clone(),
                "--right".into(),
                b.clone(),
            ],
            2e-6,
        ),
        (
            "chain",
            vec!["chain".into(), "--quats".into(), p(&c).into()],
            2e-6,
        ),
        (
            "integrate",
            vec![
                "integrate".into(),
                "--gyro".into(),
                p(&g).into(),
                "--dt".into(),
                "0.01".into(),
            ],
            1e-5,
        ),
        (
            "convert euler",
            vec![
                "convert".into(),
                "--from".into(),
                "quat".into(),
                "--to".into(),
                "euler:ZYX".into(),
                "--input".into(),
                a.clone(),
            ],
            2e-5,
        ),
        (
            "convert matrix",
            vec![
                "convert".into(),
                "--from".into(),
                "quat".into(),
                "--to".into(),
                "matrix".into(),
                "--input".into(),
                a.clone(),
            ],
            2e-6,
        ),
        (
            "imu",
            vec!["imu".into(), "--input".into(), p(&l).into()],
            1e-3,
        ),
        (
            "imu madgwick",
            vec![
                "imu".into(),
                "--input".into(),
                p(&l).into(),
                "--orientation".into(),
                "madgwick".into(),
            ],
            1e-3,
        ),
    ];
    for (name, args, tol) in cases {
        let mut outs = Vec::new();
        for backend in ["cpu", "gpu"] {
            let out = d.join(format!("{}-{backend}.csv", name.replace(' ', "_")));
            let mut all: Vec<&str> = args.iter().map(String::as_str).collect();
            all.extend(["--out", p(&out), "--chunk-rows", "256"]);
            if run_on(backend, &all).is_none() {
                return;
            }
            outs.push(csv(&out));
        }
        assert_eq!(outs[0].len(), outs[1].len(), "{name}: rows");
        assert!(!outs[0].is_empty(), "{name}: rows");
        for (r, (x, y)) in outs[0].iter().zip(&outs[1]).enumerate() {
            // Quaternion columns may differ in sign (q and −q are one rotation): compare the
            // rotations where the output is one, values elsewhere.
            let e = if name == "compose" || name == "chain" {
                let neg: Vec<f64> = y.iter().map(|v| -v).collect();
                max_diff(x, y).min(max_diff(x, &neg))
            } else {
                max_diff(x, y)
            };
            assert!(e <= tol, "{name} row {r}: cpu {x:?} gpu {y:?} ({e})");
        }
    }
}

#[test]
fn invalid_rows_keep_their_place_across_chunks_with_scalar_first_quaternions() {
    let d = dir("invalid-chunks");
    // Scalar-first, positional (no header, both files), a zero quaternion in the third 2-row
    // chunk.
    let rows = [
        "1,0,0,0",
        "0.7071067811865476,0,0,0.7071067811865476",
        "0,1,0,0",
        "0.5,0.5,0.5,0.5",
        "0,0,0,0",
        "1,0,0,0",
        "0,0,1,0",
    ];
    let q = write(&d.join("q.csv"), &format!("{}\n", rows.join("\n")));
    let v = write(
        &d.join("v.csv"),
        "1,0,0\n1,0,0\n1,0,0\n1,0,0\n1,0,0\n1,0,0\n1,0,0\n",
    );
    for policy in ["nan", "skip"] {
        let out = d.join(format!("out-{policy}.csv"));
        let o = run_cpu(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--no-header",
            "--scalar-first",
            "--chunk-rows",
            "2",
            "--on-invalid",
            policy,
        ]);
        assert!(
            o.status.success(),
            "{policy}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let got = csv(&out);
        // w, x, y, z: identity; 90° about z; 180° about x; 120° about (1, 1, 1); bad; identity;
        // 180° about y.
        let want: Vec<Option<[f64; 3]>> = vec![
            Some([1.0, 0.0, 0.0]),
            Some([0.0, 1.0, 0.0]),
            Some([1.0, 0.0, 0.0]),
            Some([0.0, 1.0, 0.0]),
            None,
            Some([1.0, 0.0, 0.0]),
            Some([-1.0, 0.0, 0.0]),
        ];
        let want: Vec<Option<[f64; 3]>> = match policy {
            "skip" => want.into_iter().filter(Option::is_some).collect(),
            _ => want,
        };
        assert_eq!(got.len(), want.len(), "{policy}: rows {got:?}");
        for (r, (g, w)) in got.iter().zip(&want).enumerate() {
            match w {
                Some(w) => assert!(max_diff(g, w) < 1e-12, "{policy} row {r}: {g:?} vs {w:?}"),
                None => assert!(g.iter().all(|x| x.is_nan()), "{policy} row {r}: {g:?}"),
            }
        }
    }
}

#[test]
fn a_hardware_gpu_requirement_is_never_met_by_a_software_adapter() {
    // What this machine has: the adapters `info` lists, each with its kind.
    let info = bin()
        .arg("info")
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let listed = String::from_utf8_lossy(&info.stdout).into_owned();
    let adapters: Vec<&str> = listed
        .lines()
        .filter(|l| l.starts_with("GPU adapter: "))
        .collect();
    let hardware = adapters.iter().any(|l| !l.contains("CPU (software)"));
    let d = dir("hardware-only");
    let (q, v) = (d.join("q.csv"), d.join("v.csv"));
    write(&q, "qx,qy,qz,qw\n0,0,0,1\n");
    write(&v, "x,y,z\n1,2,3\n");
    let discrete = |args: &[&str]| {
        bin()
            .args(args)
            .env("QUATFLUX_REQUIRE_GPU", "discrete")
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .output()
            .unwrap()
    };
    let out = d.join("out.csv");
    let o = discrete(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&v),
        "--out",
        p(&out),
        "--backend",
        "gpu",
        "--precision",
        "f32",
    ]);
    let bench = discrete(&[
        "bench",
        "--sizes",
        "256",
        "--ops",
        "rotate_each",
        "--backends",
        "gpu",
    ]);
    if hardware {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        return;
    }
    // Only software adapters here: the run and the bench's GPU rows are refused, saying why.
    for (what, o) in [("rotate", &o), ("bench", &bench)] {
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {e}");
        assert!(
            e.contains("runs on the CPU") && e.contains("vendor"),
            "{what}: {e}"
        );
    }
    assert!(!out.exists());
}
