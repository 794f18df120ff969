//! `quatflux imu --orientation vqf|vqf6d`: a BROAD trial's head through the command against the
//! `vqf` package's output (tests/data/vqf), `--bias` columns, chunks, and what is refused.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quatflux"))
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-cli-vqf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The fixture's first `n` rows: ts, then 20 values (inputs, 9D, 6D w-first, bias).
fn fixture_rows(n: usize) -> Vec<[f64; 21]> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/vqf/broad07_head.npy"
    );
    let bytes = std::fs::read(path).unwrap();
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let data: Vec<f64> = bytes[10 + header_len..]
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    data.chunks_exact(21)
        .take(n)
        .map(|r| r.try_into().unwrap())
        .collect()
}

/// A CSV log `t,gx..mz` of the rows (with the magnetometer if `mag`).
fn write_log(path: &Path, rows: &[[f64; 21]], mag: bool) {
    let mut s = String::from(if mag {
        "t,gx,gy,gz,ax,ay,az,mx,my,mz\n"
    } else {
        "t,gx,gy,gz,ax,ay,az\n"
    });
    let cols = if mag { 10 } else { 7 };
    for (k, r) in rows.iter().enumerate() {
        let t = k as f64 * r[0];
        s.push_str(&format!("{t:?}"));
        for v in &r[1..cols] {
            s.push_str(&format!(",{v:?}"));
        }
        s.push('\n');
    }
    std::fs::write(path, s).unwrap();
}

/// Runs the command; its status, stdout+stderr.
fn run(args: &[&str]) -> (bool, String) {
    let o = bin().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    (o.status.success(), text)
}

/// The output table: its header and rows.
fn read_table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn angle_deg(a: [f64; 4], b: [f64; 4]) -> f64 {
    let dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    (2.0 * dot.abs().min(1.0).acos()).to_degrees()
}

#[test]
fn vqf_through_the_command_matches_the_package_with_bias_columns() {
    let d = dir("match");
    let rows = fixture_rows(4000);
    let log = d.join("log.csv");
    write_log(&log, &rows, true);
    let (out, out_chunked) = (d.join("out.csv"), d.join("chunked.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let dt = format!("{:?}", rows[0][0]);
    let base = [
        "--precision",
        "f64",
        "imu",
        "--input",
        &s(&log),
        "--orientation",
        "vqf",
        "--bias",
        "--dt",
        &dt,
    ];
    let (ok, text) = run(&[&base[..], &["--out", &s(&out)]].concat());
    assert!(ok, "{text}");
    let (ok, text) = run(&[
        &base[..],
        &["--out", &s(&out_chunked), "--chunk-rows", "333"],
    ]
    .concat());
    assert!(ok, "{text}");
    let (header, got) = read_table(&out);
    assert_eq!(&header[..5], ["t", "qx", "qy", "qz", "qw"]);
    assert_eq!(&header[header.len() - 3..], ["bx", "by", "bz"]);
    assert_eq!(got.len(), rows.len());
    let (mut dq, mut db) = (0.0f64, 0.0f64);
    for (g, r) in got.iter().zip(&rows) {
        dq = dq.max(angle_deg(
            [g[4], g[1], g[2], g[3]],
            [r[10], r[11], r[12], r[13]],
        ));
        let b = &g[g.len() - 3..];
        for k in 0..3 {
            db = db.max((b[k] - r[18 + k]).abs().to_degrees());
        }
    }
    assert!(dq < 0.1 && db < 0.01, "{dq}° {db} °/s");
    // Given the step (a t column's is the mean of the first chunk's steps, which differs in its
    // last bits between chunk sizes), chunks continue exactly.
    assert!(
        read_table(&out_chunked).1 == got,
        "chunks of 333 rows differ from one chunk"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn vqf6d_runs_without_a_magnetometer_and_vqf_is_refused_naming_it() {
    let d = dir("6d");
    let rows = fixture_rows(1500);
    let log = d.join("log.csv");
    write_log(&log, &rows, false);
    let (log, out) = (log.to_str().unwrap(), d.join("out.csv"));
    let out = out.to_str().unwrap();
    let (ok, text) = run(&[
        "--precision",
        "f64",
        "imu",
        "--input",
        log,
        "--out",
        out,
        "--orientation",
        "vqf",
    ]);
    assert!(
        !ok && text.contains("vqf6d") && text.contains("magnetometer"),
        "{text}"
    );
    let (ok, text) = run(&[
        "--precision",
        "f64",
        "imu",
        "--input",
        log,
        "--out",
        out,
        "--orientation",
        "vqf6d",
    ]);
    assert!(ok, "{text}");
    let (_, got) = read_table(Path::new(out));
    let worst = got
        .iter()
        .zip(&rows)
        .map(|(g, r)| angle_deg([g[4], g[1], g[2], g[3]], [r[14], r[15], r[16], r[17]]))
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "{worst}°");
    let (ok, text) = run(&[
        "imu",
        "--input",
        log,
        "--out",
        out,
        "--orientation",
        "madgwick",
        "--bias",
    ]);
    assert!(!ok && text.contains("--bias"), "{text}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn uneven_timestamps_are_refused_for_vqf() {
    let d = dir("uneven");
    let log = d.join("log.csv");
    let mut s = String::from("t,gx,gy,gz,ax,ay,az\n");
    for k in 0..50 {
        let t = k as f64 * 0.01 + if k % 3 == 0 { 0.002 } else { 0.0 };
        s.push_str(&format!("{t},0,0,0,0,0,9.8\n"));
    }
    std::fs::write(&log, s).unwrap();
    let out = d.join("out.csv");
    let (ok, text) = run(&[
        "imu",
        "--input",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--orientation",
        "vqf6d",
    ]);
    assert!(!ok && text.contains("resample first"), "{text}");
    std::fs::remove_dir_all(&d).unwrap();
}
