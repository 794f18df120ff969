//! No start-up tax: a small job looks for no GPU (no instance, no driver loaded, no adapter note),
//! no driver writes on the command's stderr, and `--quiet` leaves stderr empty on success, for
//! every command.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use quatflux::{AUTO_GPU_MIN_ROWS, Backend, Engine};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quatflux"))
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-startup-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Writes a float32 NPY file of `rows` rows of `width` values (shaped `(rows, K, 4)`, chains of
/// K = `width / 4` quaternions, when named `chains.npy`).
fn npy(path: &Path, rows: usize, width: usize, row: impl Fn(usize) -> Vec<f32>) -> String {
    let shape = if path.ends_with("chains.npy") {
        format!("({rows}, {}, 4)", width / 4)
    } else {
        format!("({rows}, {width})")
    };
    let mut dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((dict.len() as u16).to_le_bytes());
    bytes.extend(dict.as_bytes());
    for r in 0..rows {
        let values = row(r);
        assert_eq!(values.len(), width);
        bytes.extend(values.iter().flat_map(|x| x.to_le_bytes()));
    }
    std::fs::write(path, bytes).unwrap();
    p(path).to_string()
}

/// Every command that reads files, on small float32 inputs (name, arguments before `--out`, the
/// output's name).
fn commands(d: &Path) -> Vec<(&'static str, Vec<String>, PathBuf)> {
    let n = 8;
    let quat = |r: usize| {
        let a = 0.3 * r as f32;
        let (s, c) = (0.5 * a).sin_cos();
        vec![0.0, 0.0, s, c]
    };
    let q = npy(&d.join("q.npy"), n, 4, quat);
    let q1 = npy(&d.join("q1.npy"), 1, 4, quat);
    let v1 = npy(&d.join("v1.npy"), 1, 3, |_| vec![1.0, 2.0, 3.0]);
    let v = npy(&d.join("v.npy"), n, 3, |r| vec![1.0, r as f32, 0.5]);
    let chains = npy(&d.join("chains.npy"), n, 8, |r| {
        [quat(r), quat(r + 1)].concat()
    });
    let gyro = npy(&d.join("gyro.npy"), n, 3, |r| {
        vec![0.1, 0.2, 0.01 * r as f32]
    });
    let accel = npy(&d.join("accel.npy"), n, 3, |_| vec![0.0, 0.1, 9.8]);
    let s = |x: &str| x.to_string();
    vec![
        (
            "rotate, 1 row",
            vec![s("rotate"), s("--quats"), q1, s("--vectors"), v1],
            d.join("rotated1.npy"),
        ),
        (
            "rotate",
            vec![s("rotate"), s("--quats"), q.clone(), s("--vectors"), v],
            d.join("rotated.npy"),
        ),
        (
            "compose",
            vec![
                s("compose"),
                s("--left"),
                q.clone(),
                s("--right"),
                q.clone(),
            ],
            d.join("composed.npy"),
        ),
        (
            "chain",
            vec![s("chain"), s("--quats"), chains],
            d.join("chained.npy"),
        ),
        (
            "integrate",
            vec![
                s("integrate"),
                s("--gyro"),
                gyro.clone(),
                s("--dt"),
                s("0.01"),
            ],
            d.join("integrated.npy"),
        ),
        (
            "imu",
            vec![
                s("imu"),
                s("--gyro"),
                gyro,
                s("--accel"),
                accel,
                s("--dt"),
                s("0.01"),
            ],
            d.join("track.npy"),
        ),
        (
            "convert",
            vec![
                s("convert"),
                s("--from"),
                s("quat"),
                s("--to"),
                s("euler:ZYX"),
                s("--input"),
                q,
            ],
            d.join("angles.npy"),
        ),
    ]
}

/// Runs the command without a runtime folder in the environment, with the Vulkan loader and
/// Mesa's EGL told to log everything on stderr, so that a driver loaded shows there.
fn run_logged(args: &[String], extra: &[&str]) -> Output {
    bin()
        .args(extra)
        .args(args)
        .env_remove("XDG_RUNTIME_DIR")
        .env("VK_LOADER_DEBUG", "error,warn,info")
        .env("EGL_LOG_LEVEL", "debug")
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_small_job_looks_for_no_gpu_and_says_why() {
    let d = dir("small");
    for (name, args, out) in commands(&d) {
        let mut args = args;
        args.extend(["--out".to_string(), p(&out).to_string()]);
        let o = run_logged(&args, &[]);
        let err = stderr(&o);
        assert!(o.status.success(), "{name}: {err}");
        assert!(std::fs::metadata(&out).unwrap().len() > 0, "{name}");
        // No driver was loaded (the loader's and EGL's logs would be here), and no adapter was
        // looked at: every line is the command's own, none about an adapter.
        for line in err.lines() {
            assert!(line.starts_with("quatflux: "), "{name}: not ours: {line}");
            assert!(!line.contains("adapter"), "{name}: {line}");
            assert!(!line.starts_with("quatflux: GPU"), "{name}: {line}");
        }
        assert!(
            err.contains("too few for a GPU to gain") && err.contains("quatflux: CPU: "),
            "{name}: the engine chosen, and why: {err}"
        );
    }
}

#[test]
fn quiet_leaves_stderr_empty_on_success_for_every_command() {
    let d = dir("quiet");
    let mut runs: Vec<(String, Vec<String>)> = Vec::new();
    for (name, mut args, out) in commands(&d) {
        args.extend(["--out".to_string(), p(&out).to_string()]);
        runs.push((name.to_string(), args.clone()));
        // The same job on a GPU adapter: the drivers are loaded, and must stay silent.
        let mut gpu = args;
        gpu.extend(["--backend".to_string(), "gpu".to_string()]);
        runs.push((format!("{name} --backend gpu"), gpu));
    }
    let s = |x: &str| x.to_string();
    runs.push((s("info"), vec![s("info")]));
    let bench = [
        "bench",
        "--ops",
        "rotate_each",
        "--sizes",
        "16",
        "--reps",
        "1",
    ];
    runs.push((s("bench"), bench.iter().map(|x| s(x)).collect()));
    let mut skipped = false;
    for (name, args) in &runs {
        // bench's note that its GPU rows are skipped: no adapter is named so.
        let mut cmd = bin();
        cmd.arg("--quiet").args(args).env_remove("XDG_RUNTIME_DIR");
        if name == "bench" {
            cmd.env("WGPU_ADAPTER_NAME", "no adapter is named so");
        }
        let o = cmd.output().unwrap();
        let err = stderr(&o);
        if name.ends_with("--backend gpu") && !o.status.success() && err.contains("no GPU adapter")
        {
            assert!(
                std::env::var("QUATFLUX_REQUIRE_GPU").as_deref() != Ok("1"),
                "QUATFLUX_REQUIRE_GPU=1: {err}"
            );
            skipped = true;
            continue;
        }
        assert!(o.status.success(), "{name}: {err}");
        assert_eq!(err, "", "{name}: --quiet prints nothing on success");
    }
    // Without --quiet the same runs have notes: the test above could fail.
    let o = bin()
        .args(&runs[0].1)
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(
        stderr(&o).contains("quatflux: rotated 1 vectors"),
        "{}",
        stderr(&o)
    );
    let o = bin()
        .args(&runs.last().unwrap().1)
        .env("WGPU_ADAPTER_NAME", "no adapter is named so")
        .output()
        .unwrap();
    assert!(stderr(&o).contains("GPU rows SKIPPED"), "{}", stderr(&o));
    if skipped {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "*** SKIPPED: --backend gpu under --quiet, no GPU adapter ***"
        );
    }
}

#[test]
fn the_library_is_told_the_size_and_says_why_it_chose_the_cpu() {
    for rows in [0, 1, AUTO_GPU_MIN_ROWS - 1] {
        let e = Engine::auto_for(rows).unwrap();
        assert!(e.gpu().is_none(), "{rows} rows: {}", e.describe());
        assert_eq!(e.notes().len(), 2, "{:?}", e.notes());
        assert!(
            e.notes()[0].contains("too few for a GPU to gain"),
            "{:?}",
            e.notes()
        );
        assert!(e.notes()[0].contains(&AUTO_GPU_MIN_ROWS.to_string()));
        assert_eq!(e.notes()[1], e.describe());
    }
    // What follows loads the drivers, which the library leaves to the environment: without a
    // runtime folder (CI sets one) Mesa would complain on this test's stderr.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "*** SKIPPED: Engine::auto_for at the threshold, XDG_RUNTIME_DIR unset ***"
        );
        return;
    }
    // At the threshold the choice is the one without a hint (here: a real GPU only).
    let (hinted, plain) = (
        Engine::auto_for(AUTO_GPU_MIN_ROWS).unwrap(),
        Engine::new(Backend::Auto).unwrap(),
    );
    assert_eq!(hinted.notes(), plain.notes());
    // The hint changes Auto only: a forced backend stays forced.
    let cpu = Engine::with_options_for(Backend::Cpu, Default::default(), Some(1)).unwrap();
    assert_eq!(cpu.notes(), [cpu.describe()]);
    if let Ok(gpu) = Engine::with_options_for(Backend::Gpu, Default::default(), Some(1)) {
        assert!(gpu.gpu().is_some(), "{}", gpu.describe());
    }
}

#[test]
fn a_short_stream_on_standard_input_looks_for_no_gpu_and_is_read_whole() {
    use std::io::Write;
    use std::process::Stdio;
    let d = dir("stdin");
    let all = commands(&d);
    let (_, args, file_out) = &all[1]; // rotate, 8 quaternions × 8 vectors, from files
    let mut args = args.clone();
    args.extend(["--out".to_string(), p(file_out).to_string()]);
    assert!(run_logged(&args, &[]).status.success());
    let want = std::fs::read(file_out).unwrap();
    let npy_data = |path: &Path| {
        let bytes = std::fs::read(path).unwrap();
        let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        bytes[10 + header..].to_vec()
    };
    // The quaternions or the vectors as a raw stream (read twice for the quaternions: rotate
    // looks at their first rows, then reads them again).
    for (name, piped) in [("quats", "q.npy"), ("vectors", "v.npy")] {
        let out = d.join(format!("from-stdin-{name}.npy"));
        let mut args: Vec<String> = args.clone();
        let at = args.iter().position(|a| a == &format!("--{name}")).unwrap();
        args[at + 1] = "-".into();
        *args.last_mut().unwrap() = p(&out).to_string();
        let mut child = bin()
            .args(&args)
            .args(["--format-in", "f32"])
            .env_remove("XDG_RUNTIME_DIR")
            .env("VK_LOADER_DEBUG", "error,warn,info")
            .env("EGL_LOG_LEVEL", "debug")
            .stdin(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let data = npy_data(&d.join(piped));
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(&data).unwrap();
        drop(stdin);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(o.status.success(), "{name} on stdin: {err}");
        assert!(
            err.lines()
                .all(|l| l.starts_with("quatflux: ") && !l.contains("adapter")),
            "{name} on stdin: a driver was loaded or an adapter looked at: {err}"
        );
        assert!(err.contains("8 rows are too few for a GPU"), "{err}");
        assert_eq!(std::fs::read(&out).unwrap(), want, "{name} on stdin");
    }
}

/// The default backend reads a raw stream ahead to learn its size; one longer than the look
/// ahead goes on from where it stopped.
#[test]
fn a_stream_longer_than_the_look_ahead_is_read_whole_in_order() {
    use std::io::Write;
    use std::process::Stdio;
    let d = dir("long-stdin");
    let n = AUTO_GPU_MIN_ROWS + 5;
    let q = npy(&d.join("q1.npy"), 1, 4, |_| vec![0.0, 0.0, 0.6, 0.8]);
    let v = npy(&d.join("v.npy"), n, 3, |r| vec![r as f32, 1.0, -0.5]);
    let (from_file, from_stdin) = (d.join("file.npy"), d.join("stdin.npy"));
    let rotate = |vectors: &str, out: &Path| {
        let mut cmd = bin();
        cmd.args(["--quiet", "--format-in", "f32", "rotate"]).args([
            "--quats",
            &q,
            "--vectors",
            vectors,
            "--out",
            p(out),
        ]);
        cmd
    };
    assert!(rotate(&v, &from_file).status().unwrap().success());
    let bytes = std::fs::read(d.join("v.npy")).unwrap();
    let header = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let mut child = rotate("-", &from_stdin)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(&bytes[10 + header..]).unwrap();
    drop(stdin);
    assert!(child.wait().unwrap().success());
    let got = std::fs::read(&from_stdin).unwrap();
    assert_eq!(got.len(), std::fs::read(&from_file).unwrap().len());
    assert!(
        got == std::fs::read(&from_file).unwrap(),
        "the stream's rows, in order"
    );
}
