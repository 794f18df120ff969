//! `quatflux slerp`, `resample`, `mean` and `align` end to end: scipy 1.17.1's answers through
//! the command (the fixtures of `tests/data/make_scipy_interp_fixtures.py`), other formats,
//! integer epoch stamps, and the refusals that name the row.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::DQuat;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-interp-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quatflux"))
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap()
}

fn ok(args: &[&str]) {
    let o = run(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn fails(args: &[&str]) -> String {
    let o = run(args);
    assert!(!o.status.success(), "{args:?} succeeded");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A CSV's header and rows.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The fixture's rows of one case (first column), without that column, as a CSV.
fn case_csv(src: &str, case: f64, header: &str, out: &Path) -> PathBuf {
    let (_, rows) = table(&fixture(src));
    let mut text = format!("{header}\n");
    for r in rows.iter().filter(|r| r[0] == case) {
        let fields: Vec<String> = r[1..].iter().map(|x| format!("{x:?}")).collect();
        text.push_str(&format!("{}\n", fields.join(",")));
    }
    std::fs::write(out, text).unwrap();
    out.to_path_buf()
}

/// A fixture with its `-1` (unweighted) weights made 1.
fn weights_of_one(src: &str, out: &Path) -> PathBuf {
    let text = std::fs::read_to_string(fixture(src)).unwrap();
    std::fs::write(out, text.replace(",-1.0,", ",1.0,")).unwrap();
    out.to_path_buf()
}

fn up_to_sign(a: &[f64], b: &[f64]) -> f64 {
    let d = |s: f64| (0..4).map(|i| (a[i] - s * b[i]).abs()).fold(0.0, f64::max);
    d(1.0).min(d(-1.0))
}

#[test]
fn slerp_command_matches_scipy_and_refuses_with_the_row() {
    let d = dir("slerp");
    let keys = case_csv(
        "scipy_slerp_keys.csv",
        1.0,
        "t,qx,qy,qz,qw",
        &d.join("keys.csv"),
    );
    let want = case_csv(
        "scipy_slerp_at.csv",
        1.0,
        "t,qx,qy,qz,qw",
        &d.join("want.csv"),
    );
    let out = d.join("out.csv");
    let (k, w, o) = (
        keys.to_str().unwrap(),
        want.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    // The wanted file is also the --at file: only its t column is read.
    ok(&["slerp", "--times", k, "--quats", k, "--at", w, "--out", o]);
    let (header, got) = table(&out);
    assert_eq!(header, ["t", "qx", "qy", "qz", "qw"]);
    let (_, want_rows) = table(&want);
    assert_eq!(got.len(), want_rows.len());
    for (g, w) in got.iter().zip(&want_rows) {
        assert_eq!(g[0], w[0]);
        let diff = (1..5).map(|i| (g[i] - w[i]).abs()).fold(0.0, f64::max);
        assert!(diff <= 1e-12, "t={}: {g:?} vs scipy {w:?}", g[0]);
    }
    // Outside the keys: refused, naming the row; --clamp takes the end.
    let late = d.join("late.csv");
    std::fs::write(&late, "t\n1.0\n9.0\n").unwrap();
    let err = fails(&[
        "slerp",
        "--times",
        k,
        "--quats",
        k,
        "--at",
        late.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert!(err.contains("row 1") && err.contains("outside"), "{err}");
    ok(&[
        "slerp",
        "--times",
        k,
        "--quats",
        k,
        "--at",
        late.to_str().unwrap(),
        "--out",
        o,
        "--clamp",
    ]);
    let (_, got) = table(&out);
    let (_, key_rows) = table(&keys);
    assert!(up_to_sign(&got[1][1..], &key_rows[3][1..]) < 1e-15);
    // Key times not increasing: the row is named.
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "t,qx,qy,qz,qw\n0,0,0,0,1\n2,0,0,1,0\n2,1,0,0,0\n").unwrap();
    let b = bad.to_str().unwrap();
    let err = fails(&[
        "slerp",
        "--times",
        b,
        "--quats",
        b,
        "--at",
        late.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert!(
        err.contains("row 2") && err.contains("strictly increasing"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn slerp_reads_epoch_nanosecond_stamps_exactly() {
    let d = dir("stamps");
    // 1.7e18 ns: f64 keeps 256 ns of it; the stamps are read as integers, the first subtracted.
    let base: i64 = 1_700_000_000_123_456_789;
    let keys = d.join("keys.csv");
    let q1 = DQuat::from_rotation_z(1.0);
    std::fs::write(
        &keys,
        format!(
            "t,qx,qy,qz,qw\n{base},0,0,0,1\n{},{},{},{},{}\n",
            base + 1000,
            q1.x,
            q1.y,
            q1.z,
            q1.w
        ),
    )
    .unwrap();
    let at = d.join("at.csv");
    std::fs::write(&at, format!("t\n{}\n{}\n", base + 250, base + 1000)).unwrap();
    let out = d.join("out.csv");
    let k = keys.to_str().unwrap();
    ok(&[
        "slerp",
        "--times",
        k,
        "--quats",
        k,
        "--at",
        at.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--time-unit",
        "ns",
    ]);
    let (_, got) = table(&out);
    let want = DQuat::from_rotation_z(0.25).to_array();
    assert!(up_to_sign(&got[0][1..], &want) < 1e-12, "{:?}", got[0]);
    assert!(up_to_sign(&got[1][1..], &q1.to_array()) < 1e-15);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn mean_command_matches_scipy_per_group_in_csv_and_npy() {
    let d = dir("mean");
    let input = weights_of_one("scipy_mean_in.csv", &d.join("in.csv"));
    let out = d.join("means.csv");
    let i = input.to_str().unwrap();
    ok(&[
        "mean",
        "--quats",
        i,
        "--weights",
        i,
        "--groups",
        i,
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, got) = table(&out);
    assert_eq!(header, ["group", "qx", "qy", "qz", "qw"]);
    let (_, want) = table(&fixture("scipy_mean_out.csv"));
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g[0], w[0], "labels ascending");
        assert!(
            up_to_sign(&g[1..], &w[1..]) <= 1e-12,
            "group {}: {g:?} vs {w:?}",
            w[0]
        );
    }
    // NPY has no names: the means alone, (groups, 4), float32 from --precision f32.
    let npy = d.join("means.npy");
    ok(&[
        "mean",
        "--quats",
        i,
        "--weights",
        i,
        "--groups",
        i,
        "--out",
        npy.to_str().unwrap(),
        "--precision",
        "f32",
    ]);
    let bytes = std::fs::read(&npy).unwrap();
    let header = String::from_utf8_lossy(&bytes[10..bytes.len().min(128)]).into_owned();
    assert!(
        header.contains("(6, 4)") && header.contains("<f4"),
        "{header}"
    );
    let body: Vec<f32> = bytes[bytes.len() - 6 * 4 * 4..]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    for (g, w) in body.chunks_exact(4).zip(&want) {
        let g: Vec<f64> = g.iter().map(|x| f64::from(*x)).collect();
        assert!(up_to_sign(&g, &w[1..]) <= 2e-6, "{g:?} vs {w:?}");
    }
    // Ungrouped: one row, no group column.
    ok(&["mean", "--quats", i, "--out", out.to_str().unwrap()]);
    let (header, got) = table(&out);
    assert_eq!((header.len(), got.len()), (4, 1));
    // Empty input: refused (scipy: the mean of an empty set is undefined).
    let empty = d.join("empty.csv");
    std::fs::write(&empty, "qx,qy,qz,qw\n").unwrap();
    let err = fails(&[
        "mean",
        "--quats",
        empty.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("empty"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn align_command_matches_scipy_per_group() {
    let d = dir("align");
    let input = weights_of_one("scipy_align_in.csv", &d.join("in.csv"));
    let out = d.join("rot.csv");
    let i = input.to_str().unwrap();
    ok(&[
        "align",
        "--a",
        i,
        "--b",
        i,
        "--weights",
        i,
        "--groups",
        i,
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, got) = table(&out);
    assert_eq!(header, ["group", "qx", "qy", "qz", "qw", "rssd"]);
    let (_, want) = table(&fixture("scipy_align_out.csv"));
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g[0], w[0]);
        assert!(
            up_to_sign(&g[1..5], &w[1..5]) <= 1e-12,
            "group {}: {g:?} vs {w:?}",
            w[0]
        );
        assert!(
            (g[5] - w[5]).abs() <= 1e-7,
            "group {} rssd {} vs {}",
            w[0],
            g[5],
            w[5]
        );
    }
    // One pair, no weights: the shortest rotation, x onto y.
    let pair = d.join("pair.csv");
    std::fs::write(&pair, "ax,ay,az,bx,by,bz\n0,1,0,1,0,0\n").unwrap();
    let p = pair.to_str().unwrap();
    ok(&["align", "--a", p, "--b", p, "--out", out.to_str().unwrap()]);
    let (_, got) = table(&out);
    let h = 0.5f64.sqrt();
    assert!(
        up_to_sign(&got[0][..4], &[0.0, 0.0, h, h]) < 1e-15,
        "{:?}",
        got[0]
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn resample_interpolates_quaternions_by_slerp_and_the_rest_linearly() {
    let d = dir("resample");
    let track = d.join("track.csv");
    let q1 = DQuat::from_rotation_x(0.8);
    std::fs::write(
        &track,
        format!(
            "t,qx,qy,qz,qw,ax,ay,az\n10,0,0,0,1,1,2,3\n11,{},{},{},{},3,2,-1\n",
            q1.x, q1.y, q1.z, q1.w
        ),
    )
    .unwrap();
    let out = d.join("out.csv");
    let t = track.to_str().unwrap();
    ok(&[
        "resample",
        "--input",
        t,
        "--rate",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (header, got) = table(&out);
    assert_eq!(header, ["t", "qx", "qy", "qz", "qw", "ax", "ay", "az"]);
    assert_eq!(got.len(), 5, "10, 10.25, …, 11");
    for (k, row) in got.iter().enumerate() {
        let f = k as f64 / 4.0;
        assert!((row[0] - (10.0 + f)).abs() < 1e-12);
        let want = DQuat::from_rotation_x(0.8 * f).to_array();
        assert!(up_to_sign(&row[1..5], &want) < 1e-12, "{row:?}");
        assert!((row[5] - (1.0 + 2.0 * f)).abs() < 1e-12);
        assert_eq!(row[6], 2.0);
        assert!((row[7] - (3.0 - 4.0 * f)).abs() < 1e-12);
    }
    let at = d.join("at.csv");
    std::fs::write(&at, "t\n10.5\n12\n").unwrap();
    let err = fails(&[
        "resample",
        "--input",
        t,
        "--at",
        at.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("outside"), "{err}");
    ok(&[
        "resample",
        "--input",
        t,
        "--at",
        at.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--clamp",
    ]);
    let (_, got) = table(&out);
    assert_eq!(got[1][0], 12.0);
    assert_eq!(got[1][5..], [3.0, 2.0, -1.0]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn resample_reads_and_writes_a_tum_trajectory() {
    let d = dir("tum");
    let track = d.join("traj.tum");
    let h = 0.5f64.sqrt();
    std::fs::write(
        &track,
        format!("# t tx ty tz qx qy qz qw\n0 0 0 0 0 0 0 1\n1 1 2 3 0 0 {h} {h}\n"),
    )
    .unwrap();
    let out = d.join("out.tum");
    ok(&[
        "resample",
        "--input",
        track.to_str().unwrap(),
        "--rate",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 5);
    let mid = &rows[2];
    assert_eq!(mid[..4], [0.5, 0.5, 1.0, 1.5]);
    let want = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_4).to_array();
    assert!(up_to_sign(&mid[4..], &want) < 1e-12, "{mid:?}");
    let _ = std::fs::remove_dir_all(&d);
}
