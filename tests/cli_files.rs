//! The command on NPY and raw files, streamed in chunks: NumPy-written fixtures (expected values
//! from scipy, `tests/data/make_npy_fixtures.py`), every bad-input case named in the issue, the
//! invalid-row policy, state carried across chunks, interrupts and the progress bar.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quatflux"))
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/npy")
        .join(name)
}

fn run(args: &[&str]) -> Output {
    bin()
        .args(args)
        .args(["--backend", "cpu"])
        .output()
        .unwrap()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

fn err(o: &Output) -> String {
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// An NPY file read by this test's own parser: (descr, shape, values as f64).
fn npy(path: &Path) -> (String, Vec<usize>, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ => (
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            12,
        ),
    };
    assert_eq!((start + len) % 64, 0, "the header is padded to 64 bytes");
    let text = std::str::from_utf8(&bytes[start..start + len]).unwrap();
    assert!(
        text.ends_with('\n') && text.contains("'fortran_order': False"),
        "{} {text:?}",
        path.display()
    );
    let descr = text.split("'descr': '").nth(1).unwrap()[..3].to_string();
    let shape_text = text
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let shape: Vec<usize> = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let data = &bytes[start + len..];
    let values: Vec<f64> = match descr.as_str() {
        "<f8" => data
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect(),
        "<f4" => data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()) as f64)
            .collect(),
        d => panic!("unexpected descr {d}"),
    };
    assert_eq!(
        values.len(),
        shape.iter().product::<usize>(),
        "data fills the shape"
    );
    (descr, shape, values)
}

/// Writes an NPY file by hand (the format's spec): version 1.0, `descr`, C order.
fn write_npy(path: &Path, descr: &str, shape: &str, data: &[u8]) {
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((dict.len() as u16).to_le_bytes());
    bytes.extend(dict.as_bytes());
    bytes.extend(data);
    std::fs::write(path, bytes).unwrap();
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn csv(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// No output and no temporary file left in `d` besides the `keep` files.
fn only(d: &Path, keep: &[&str]) {
    let mut names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = keep.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want, "nothing else may be left in {}", d.display());
}

#[test]
fn numpy_files_rotate_as_scipy_does_in_the_input_precision() {
    let d = dir("npy");
    // f64 in, f64 out.
    let out = d.join("r.npy");
    ok(&run(&[
        "rotate",
        "--quats",
        p(&fixture("quats_f64.npy")),
        "--vectors",
        p(&fixture("vectors_f64.npy")),
        "--out",
        p(&out),
    ]));
    let (descr, shape, got) = npy(&out);
    let (_, _, want) = npy(&fixture("rotated_f64.npy"));
    assert_eq!((descr.as_str(), shape), ("<f8", vec![5, 3]));
    assert!(max_diff(&got, &want) < 1e-12);
    // float32 in: f32 engine and output, unless --precision says otherwise.
    let args = |out: &Path| {
        vec![
            "rotate".to_string(),
            "--quats".into(),
            p(&fixture("quats_f32.npy")).into(),
            "--vectors".into(),
            p(&fixture("vectors_f32.npy")).into(),
            "--out".into(),
            p(out).into(),
        ]
    };
    let out32 = d.join("r32.npy");
    ok(&bin()
        .args(args(&out32))
        .args(["--backend", "cpu"])
        .output()
        .unwrap());
    let (descr, _, got) = npy(&out32);
    assert_eq!(descr, "<f4");
    // Inputs rounded to f32 (|v| ≤ 30): 1e-5 relative of the vector, plus f32 rotation rounding.
    assert!(max_diff(&got, &want) < 1e-4);
    let out64 = d.join("r64.npy");
    ok(&bin()
        .args(args(&out64))
        .args(["--backend", "cpu", "--precision", "f64"])
        .output()
        .unwrap());
    assert_eq!(npy(&out64).0, "<f8");
    // One quaternion of shape (4,) for every vector; NPY format version 2.0 read too.
    let outs = d.join("rs.csv");
    ok(&run(&[
        "rotate",
        "--quats",
        p(&fixture("quat_single_f64.npy")),
        "--vectors",
        p(&fixture("vectors_v2.npy")),
        "--out",
        p(&outs),
    ]));
    let got: Vec<f64> = csv(&outs).concat();
    assert!(max_diff(&got, &npy(&fixture("rotated_single_f64.npy")).2) < 1e-12);
    // Big-endian float64 is read as such.
    let outb = d.join("rb.npy");
    ok(&run(&[
        "rotate",
        "--quats",
        p(&fixture("quats_f64.npy")),
        "--vectors",
        p(&fixture("vectors_big_endian.npy")),
        "--out",
        p(&outb),
    ]));
    assert!(max_diff(&npy(&outb).2, &want) < 1e-12);
}

#[test]
fn chains_and_matrices_keep_their_numpy_shapes() {
    let d = dir("shapes");
    let out = d.join("c.npy");
    ok(&run(&[
        "chain",
        "--quats",
        p(&fixture("chain_f32.npy")),
        "--out",
        p(&out),
    ]));
    let (descr, shape, got) = npy(&out);
    assert_eq!((descr.as_str(), shape), ("<f4", vec![3, 4]));
    let (_, _, want) = npy(&fixture("chain_expected_f64.npy"));
    for (g, w) in got.chunks(4).zip(want.chunks(4)) {
        let n = g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let g: Vec<f64> = g.iter().map(|x| x / n).collect();
        let d = max_diff(&g, w).min(max_diff(&g.iter().map(|x| -x).collect::<Vec<_>>(), w));
        assert!(d < 1e-6, "chain row {g:?} vs {w:?}");
    }
    // (N, 3, 3) matrices → Euler (CSV) → matrices (NPY (N, 3, 3)) round trip.
    let e = d.join("e.csv");
    ok(&run(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "euler:ZYX",
        "--input",
        p(&fixture("matrices_f64.npy")),
        "--out",
        p(&e),
    ]));
    let m = d.join("m.npy");
    ok(&run(&[
        "convert",
        "--from",
        "euler:ZYX",
        "--to",
        "matrix",
        "--input",
        p(&e),
        "--out",
        p(&m),
    ]));
    let (descr, shape, got) = npy(&m);
    assert_eq!((descr.as_str(), shape), ("<f8", vec![2, 3, 3]));
    assert!(max_diff(&got, &npy(&fixture("matrices_f64.npy")).2) < 1e-12);
}

#[test]
fn raw_float_files_take_their_shape_from_the_command_or_from_shape() {
    let d = dir("raw");
    let (_, _, q) = npy(&fixture("quats_f64.npy"));
    let (_, _, v) = npy(&fixture("vectors_f64.npy"));
    let (_, _, want) = npy(&fixture("rotated_f64.npy"));
    let qf = d.join("q.f32");
    let vf = d.join("v.f32");
    std::fs::write(
        &qf,
        f32_bytes(&q.iter().map(|&x| x as f32).collect::<Vec<_>>()),
    )
    .unwrap();
    std::fs::write(
        &vf,
        f32_bytes(&v.iter().map(|&x| x as f32).collect::<Vec<_>>()),
    )
    .unwrap();
    let out = d.join("o.f32");
    ok(&run(&[
        "rotate",
        "--quats",
        p(&qf),
        "--vectors",
        p(&vf),
        "--out",
        p(&out),
    ]));
    let got: Vec<f64> = std::fs::read(&out)
        .unwrap()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()) as f64)
        .collect();
    assert!(max_diff(&got, &want) < 1e-4);
    // A raw chain needs its K: --shape=-1,K,4; a stated row count is checked.
    let (_, _, chain) = npy(&fixture("chain_f32.npy"));
    let cf = d.join("chain.f32");
    std::fs::write(
        &cf,
        f32_bytes(&chain.iter().map(|&x| x as f32).collect::<Vec<_>>()),
    )
    .unwrap();
    let e = err(&run(&[
        "chain",
        "--quats",
        p(&cf),
        "--out",
        p(&d.join("c.csv")),
    ]));
    assert!(e.contains("chain.f32") && e.contains("--shape"), "{e}");
    ok(&run(&[
        "chain",
        "--quats",
        p(&cf),
        "--out",
        p(&d.join("c.csv")),
        "--shape=-1,2,4",
    ]));
    assert_eq!(csv(&d.join("c.csv")).len(), 3);
    let e = err(&run(&[
        "chain",
        "--quats",
        p(&cf),
        "--out",
        p(&d.join("c2.csv")),
        "--shape=4,2,4",
    ]));
    assert!(e.contains("--shape says 4 rows, the file holds 3"), "{e}");
    // A size that is not whole rows.
    let cut = d.join("cut.f32");
    std::fs::write(&cut, &std::fs::read(&vf).unwrap()[..50]).unwrap();
    let e = err(&run(&[
        "rotate",
        "--quats",
        p(&qf),
        "--vectors",
        p(&cut),
        "--out",
        p(&d.join("x.csv")),
    ]));
    assert!(
        e.contains("cut.f32: truncated or not vectors rows: 50 bytes"),
        "{e}"
    );
    only(
        &d,
        &["q.f32", "v.f32", "o.f32", "chain.f32", "c.csv", "cut.f32"],
    );
}

#[test]
fn bad_npy_files_are_named_and_refused() {
    let d = dir("badnpy");
    let q = fixture("quat_single_f64.npy");
    let case = |name: &str, bytes: Option<Vec<u8>>, want: &str| {
        let path = d.join(name);
        if let Some(b) = bytes {
            std::fs::write(&path, b).unwrap();
        }
        let out = d.join("out.csv");
        let e = err(&run(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&path),
            "--out",
            p(&out),
        ]));
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
        assert!(!out.exists());
    };
    case("missing.npy", None, "cannot open");
    case("empty.npy", Some(Vec::new()), "empty");
    case(
        "text.npy",
        Some(b"x,y,z\n1,2,3\n".to_vec()),
        "not an NPY file",
    );
    let good = std::fs::read(fixture("vectors_f64.npy")).unwrap();
    case(
        "truncated.npy",
        Some(good[..good.len() - 8].to_vec()),
        "truncated",
    );
    case("short_header.npy", Some(good[..40].to_vec()), "truncated");
    case(
        "long.npy",
        Some([&good[..], &[0u8; 8]].concat()),
        "past the end",
    );
    let mut bad_len = good.clone();
    bad_len[8] = 0xff;
    bad_len[9] = 0xff;
    case("bad_length.npy", Some(bad_len), "truncated");
    let mut garbled = good.clone();
    garbled[20..30].copy_from_slice(b"@@@@@@@@@@");
    case("garbled.npy", Some(garbled), "corrupt NPY header");
    for (name, want) in [
        ("vectors_int32.npy", "unsupported dtype '<i4'"),
        ("object.npy", "pickled object array"),
        ("vectors_fortran.npy", "Fortran order"),
    ] {
        let e = err(&run(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&fixture(name)),
            "--out",
            p(&d.join("out.csv")),
        ]));
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
    }
    // A shape that does not fit: quaternions given where vectors are read.
    let e = err(&run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&fixture("quats_f64.npy")),
        "--out",
        p(&d.join("out.csv")),
    ]));
    assert!(
        e.contains("shape (5, 4) does not fit vectors: expected (N, 3)"),
        "{e}"
    );
    // NaN in an NPY file: named by row.
    let path = d.join("nan.npy");
    write_npy(
        &path,
        "<f8",
        "(2, 3)",
        &f64_bytes(&[1.0, 2.0, 3.0, 4.0, f64::NAN, 6.0]),
    );
    let e = err(&run(&[
        "rotate",
        "--quats",
        p(&q),
        "--vectors",
        p(&path),
        "--out",
        p(&d.join("o.npy")),
    ]));
    assert!(e.contains("nan.npy: row 1: vectors is not finite"), "{e}");
    only(
        &d,
        &[
            "empty.npy",
            "text.npy",
            "truncated.npy",
            "short_header.npy",
            "long.npy",
            "bad_length.npy",
            "garbled.npy",
            "nan.npy",
        ],
    );
}

#[test]
fn inputs_of_different_lengths_are_named_with_both_counts() {
    let d = dir("lengths");
    // Streaming CSV: found in the chunk where one ends, counted to the end.
    let l = d.join("l.csv");
    let r = d.join("r.csv");
    std::fs::write(&l, format!("x,y,z,w\n{}", "0,0,0,1\n".repeat(10))).unwrap();
    std::fs::write(&r, format!("x,y,z,w\n{}", "0,0,0,1\n".repeat(13))).unwrap();
    let e = err(&run(&[
        "compose",
        "--left",
        p(&l),
        "--right",
        p(&r),
        "--out",
        p(&d.join("o.csv")),
        "--chunk-rows",
        "4",
    ]));
    assert!(
        e.contains("l.csv has 10 rows but") && e.contains("r.csv has 13 rows"),
        "{e}"
    );
    // NPY: refused before any work.
    let e = err(&run(&[
        "rotate",
        "--quats",
        p(&fixture("quats_f64.npy")),
        "--vectors",
        p(&fixture("matrices_f64.npy")),
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("does not fit vectors"), "{e}");
    let v2 = d.join("v2.npy");
    write_npy(&v2, "<f8", "(2, 3)", &f64_bytes(&[0.0; 6]));
    let e = err(&run(&[
        "rotate",
        "--quats",
        p(&fixture("quats_f64.npy")),
        "--vectors",
        p(&v2),
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(
        e.contains("quats_f64.npy has 5 rows but") && e.contains("v2.npy has 2"),
        "{e}"
    );
    only(&d, &["l.csv", "r.csv", "v2.npy"]);
}

#[test]
fn options_and_destinations_are_checked() {
    let d = dir("options");
    let g = d.join("g.csv");
    std::fs::write(&g, "gx,gy,gz\n0,0,1\n0,0,1\n").unwrap();
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("invalid dt: 0"), "{e}");
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt=-0.1",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("invalid dt: -0.1"), "{e}");
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "NaN",
        "--out",
        p(&d.join("o.csv")),
    ]));
    assert!(e.contains("invalid dt"), "{e}");
    for bad in ["1,2,3", "a,b,c,d", "0,0,0,0", "1,0,0,inf"] {
        let e = err(&run(&[
            "integrate",
            "--gyro",
            p(&g),
            "--dt",
            "0.1",
            &format!("--initial={bad}"),
            "--out",
            p(&d.join("o.csv")),
        ]));
        assert!(e.contains("--initial"), "{bad}: {e}");
    }
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("nowhere/o.csv")),
    ]));
    assert!(
        e.contains("the output folder") && e.contains("does not exist"),
        "{e}"
    );
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.txt")),
    ]));
    assert!(e.contains("o.txt: unknown format"), "{e}");
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.csv")),
        "--on-invalid",
        "skip",
    ]));
    assert!(e.contains("does not apply to integrate"), "{e}");
    let e = err(&run(&[
        "integrate",
        "--gyro",
        p(&g),
        "--dt",
        "0.1",
        "--out",
        p(&d.join("o.csv")),
        "--shape",
        "x",
    ]));
    assert!(e.contains("--shape"), "{e}");
    only(&d, &["g.csv"]);
}

#[test]
fn invalid_rows_follow_the_policy() {
    let d = dir("policy");
    let q = d.join("q.csv");
    let v = d.join("v.csv");
    std::fs::write(
        &q,
        "qx,qy,qz,qw\n0,0,0,1\n0,0,0,0\n0,0,1,0\nnan,0,0,1\n0,0,0,1\n",
    )
    .unwrap();
    std::fs::write(&v, "x,y,z\n1,2,3\n1,2,3\n1,2,3\n1,2,3\n4,inf,6\n").unwrap();
    let args = |out: &Path, policy: &str| {
        run(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(out),
            "--on-invalid",
            policy,
            "--chunk-rows",
            "2",
        ])
    };
    let e = err(&args(&d.join("e.csv"), "error"));
    assert!(
        e.contains("q.csv: line 3 (data row 2): quats has zero norm"),
        "{e}"
    );
    let o = args(&d.join("s.csv"), "skip");
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("3 of 5 rows were invalid"));
    assert_eq!(
        csv(&d.join("s.csv")),
        vec![vec![1.0, 2.0, 3.0], vec![-1.0, -2.0, 3.0]]
    );
    ok(&args(&d.join("n.csv"), "nan"));
    let text = std::fs::read_to_string(d.join("n.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(
        rows,
        [
            "1.0,2.0,3.0",
            "NaN,NaN,NaN",
            "-1.0,-2.0,3.0",
            "NaN,NaN,NaN",
            "NaN,NaN,NaN"
        ]
    );
    // A singular matrix is caught by the engine itself, and stood in for the same way.
    let m = d.join("m.csv");
    std::fs::write(
        &m,
        "m00,m01,m02,m10,m11,m12,m20,m21,m22\n1,0,0,0,1,0,0,0,1\n0,0,0,0,0,0,0,0,0\n0,-1,0,1,0,0,0,0,1\n",
    )
    .unwrap();
    let o = run(&[
        "convert",
        "--from",
        "matrix",
        "--to",
        "quat",
        "--input",
        p(&m),
        "--out",
        p(&d.join("mq.csv")),
        "--on-invalid",
        "skip",
    ]);
    ok(&o);
    let rows = csv(&d.join("mq.csv"));
    assert_eq!(rows.len(), 2);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(max_diff(&rows[1], &[0.0, 0.0, h, h]) < 1e-12, "{rows:?}");
}

#[test]
fn the_sample_log_gives_back_its_known_motion() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let truth = csv(&root.join("data/sample_imu_truth.csv"));
    let d = dir("sample");
    // (precision, orientation, velocity m/s, position m, magnetic field µT) bounds over 60 s.
    for (precision, bq, bv, bp, bm) in [
        ("f64", 1e-9, 1e-5, 1e-4, 1e-9),
        ("f32", 1e-5, 1e-3, 1e-2, 1e-3),
    ] {
        let out = d.join(format!("track-{precision}.csv"));
        ok(&run(&[
            "imu",
            "--input",
            p(&root.join("data/sample_imu.csv")),
            "--out",
            p(&out),
            "--precision",
            precision,
        ]));
        let track = csv(&out);
        assert_eq!(track.len(), truth.len());
        for (got, want) in track.iter().zip(&truth) {
            assert!((got[0] - want[0]).abs() < 1e-9, "t");
            let q = max_diff(&got[1..5], &want[1..5]).min(max_diff(
                &got[1..5].iter().map(|x| -x).collect::<Vec<_>>(),
                &want[1..5],
            ));
            assert!(
                q < bq,
                "{precision} t = {}: orientation off by {q}",
                want[0]
            );
            assert!(
                max_diff(&got[8..11], &want[5..8]) < bv,
                "{precision} t = {}: velocity",
                want[0]
            );
            assert!(
                max_diff(&got[11..14], &want[8..11]) < bp,
                "{precision} t = {}: position",
                want[0]
            );
            assert!(
                max_diff(&got[14..17], &[0.0, 22.0, -42.0]) < bm,
                "{precision}: magnetic field"
            );
        }
    }
}

fn sensor_log(n: usize) -> String {
    // A smooth rotation about a tilted axis with changing rate, and a moving accelerometer.
    let mut s = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..n {
        let t = k as f64 * 0.01;
        let (gx, gy, gz) = (0.3 * (0.7 * t).sin(), 0.2, 0.5 * (0.3 * t).cos());
        let (ax, ay, az) = (
            (1.1 * t).sin(),
            0.2 * (0.4 * t).cos(),
            9.80665 + 0.1 * t.sin(),
        );
        s += &format!("{t},{gx},{gy},{gz},{ax},{ay},{az},0.2,0.1,-0.4\n");
    }
    s
}

#[test]
fn integrate_and_imu_carry_their_state_across_chunks() {
    let d = dir("carry");
    let log = d.join("log.csv");
    std::fs::write(&log, sensor_log(1000)).unwrap();
    let g = d.join("g.csv");
    let text = std::fs::read_to_string(&log).unwrap();
    let gyro: String = text
        .lines()
        .map(|l| l.split(',').skip(1).take(3).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    std::fs::write(&g, gyro).unwrap();
    for precision in ["f64", "f32"] {
        let whole = d.join(format!("whole-{precision}.csv"));
        let parts = d.join(format!("parts-{precision}.csv"));
        for (out, chunk) in [(&whole, "1000000"), (&parts, "7")] {
            ok(&run(&[
                "imu",
                "--input",
                p(&log),
                "--out",
                p(out),
                "--chunk-rows",
                chunk,
                "--precision",
                precision,
            ]));
        }
        let (a, b) = (csv(&whole), csv(&parts));
        assert_eq!(a.len(), 1000);
        // f64: rounding only; f32: the chunk seams re-round the carried state (velocities ~10 m/s,
        // positions ~50 m here).
        let tol = if precision == "f64" { 1e-9 } else { 2e-3 };
        for (ra, rb) in a.iter().zip(&b) {
            assert!(max_diff(ra, rb) < tol, "{precision}: {ra:?} vs {rb:?}");
        }
        let whole = d.join(format!("qwhole-{precision}.csv"));
        let parts = d.join(format!("qparts-{precision}.csv"));
        for (out, chunk) in [(&whole, "1000000"), (&parts, "7")] {
            ok(&run(&[
                "integrate",
                "--gyro",
                p(&g),
                "--dt",
                "0.01",
                "--out",
                p(out),
                "--chunk-rows",
                chunk,
                "--precision",
                precision,
            ]));
        }
        let tol = if precision == "f64" { 1e-12 } else { 1e-5 };
        for (ra, rb) in csv(&whole).iter().zip(&csv(&parts)) {
            assert!(max_diff(ra, rb) < tol, "{precision}: {ra:?} vs {rb:?}");
        }
    }
}

#[test]
fn an_interrupt_leaves_no_output_and_no_temporary_file() {
    let d = dir("interrupt");
    let v = d.join("v.f64");
    let n = 4_000_000usize;
    let values: Vec<f64> = (0..3 * n).map(|i| (i % 97) as f64).collect();
    std::fs::write(&v, f64_bytes(&values)).unwrap();
    let q = d.join("q.csv");
    std::fs::write(&q, "qx,qy,qz,qw\n0,0,1,1\n").unwrap();
    let out = d.join("o.csv");
    let child = bin()
        .args([
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--chunk-rows",
            "1000",
        ])
        .args(["--backend", "cpu"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until it is writing (its temporary file exists), then Ctrl-C.
    let start = std::time::Instant::now();
    loop {
        let writing = std::fs::read_dir(&d).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".partial")
        });
        if writing {
            break;
        }
        assert!(
            start.elapsed().as_secs() < 60,
            "the run never started writing"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    // The shell's own `kill`: no separate binary needed.
    let status = Command::new("sh")
        .args(["-c", &format!("kill -INT {}", child.id())])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    only(&d, &["v.f64", "q.csv"]);
}

#[test]
fn progress_is_drawn_on_a_terminal_only() {
    let d = dir("progress");
    let v = d.join("v.csv");
    let mut text = String::from("x,y,z\n");
    for i in 0..200_000 {
        text += &format!("{i},1,2\n");
    }
    std::fs::write(&v, text).unwrap();
    let q = d.join("q.csv");
    std::fs::write(&q, "qx,qy,qz,qw\n0,0,1,1\n").unwrap();
    let cmd = |out: &str, extra: &str| {
        format!(
            "{} rotate --quats {} --vectors {} --out {} --backend cpu --chunk-rows 1000 {extra}",
            env!("CARGO_BIN_EXE_quatflux"),
            p(&q),
            p(&v),
            p(&d.join(out))
        )
    };
    // Not a terminal: no bar.
    let o = Command::new("sh")
        .args(["-c", &cmd("a.csv", "")])
        .output()
        .unwrap();
    ok(&o);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("rows/s"));
    // A terminal (`script` gives the command a pseudo-terminal): a bar with rows/s.
    let Ok(o) = Command::new("script")
        .args(["-qec", &cmd("b.csv", ""), "/dev/null"])
        .output()
    else {
        eprintln!("SKIPPED: no `script` command to make a terminal");
        return;
    };
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("rows/s"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let o = Command::new("script")
        .args(["-qec", &cmd("c.csv", "--quiet"), "/dev/null"])
        .output()
        .unwrap();
    ok(&o);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("rows/s"));
    assert_eq!(
        std::fs::read(d.join("a.csv")).unwrap(),
        std::fs::read(d.join("b.csv")).unwrap()
    );
}

#[test]
fn chunked_runs_write_what_one_chunk_writes() {
    let d = dir("chunks");
    let v = d.join("v.csv");
    let q = d.join("q.csv");
    let (mut vt, mut qt) = (String::from("x,y,z\n"), String::from("qx,qy,qz,qw\n"));
    for i in 0..1001 {
        let f = i as f64;
        vt += &format!("{},{},{}\n", f.sin(), f.cos(), 0.5 * f);
        qt += &format!("{},{},{},{}\n", (0.3 * f).sin(), 0.2, (0.7 * f).cos(), 1.0);
    }
    std::fs::write(&v, vt).unwrap();
    std::fs::write(&q, qt).unwrap();
    for chunk in ["1", "10", "1000", "1001", "5000"] {
        let out = d.join(format!("o{chunk}.npy"));
        ok(&run(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&v),
            "--out",
            p(&out),
            "--chunk-rows",
            chunk,
        ]));
        let out = d.join(format!("e{chunk}.csv"));
        ok(&run(&[
            "convert",
            "--from",
            "quat",
            "--to",
            "euler:zyx",
            "--input",
            p(&q),
            "--out",
            p(&out),
            "--chunk-rows",
            chunk,
        ]));
    }
    // An output gets an ordinary file's permissions, as a file the user made there would.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::File::create(d.join("plain")).unwrap();
        let mode = |f: &str| std::fs::metadata(d.join(f)).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode("o1.npy"), mode("plain"));
        assert_eq!(mode("e1.csv"), mode("plain"));
    }
    let (_, shape, first) = npy(&d.join("o1.npy"));
    assert_eq!(shape, vec![1001, 3]);
    for chunk in ["10", "1000", "1001", "5000"] {
        assert_eq!(
            npy(&d.join(format!("o{chunk}.npy"))).2,
            first,
            "--chunk-rows {chunk}"
        );
        assert_eq!(
            std::fs::read(d.join(format!("e{chunk}.csv"))).unwrap(),
            std::fs::read(d.join("e1.csv")).unwrap()
        );
    }
}

#[test]
fn imu_with_an_orientation_filter_tracks_a_turning_sensor() {
    use glam::{DQuat, DVec3};
    // A turning sensor with noise and a gyro bias (tests/common), as a CSV log.
    let bias = DVec3::new(0.005, -0.004, 0.003);
    let rec = common::filter_recording(6000, 0.01, 0.0, bias, (0.01, 0.05, 0.5), 3);
    let d = dir("filter");
    let log = d.join("log.csv");
    let mut text = String::from("t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
    for k in 0..rec.gyro.len() {
        let (g, a, m) = (rec.gyro[k], rec.accel[k], rec.mag[k]);
        text += &format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            k as f64 * 0.01,
            g.x,
            g.y,
            g.z,
            a.x,
            a.y,
            a.z,
            m.x,
            m.y,
            m.z
        );
    }
    std::fs::write(&log, text).unwrap();
    let q0 = rec.truth[0];
    let initial = format!("--initial={},{},{},{}", q0.x, q0.y, q0.z, q0.w);
    for (orientation, gains) in [
        ("madgwick", vec!["--beta", "0.1"]),
        ("mahony", vec!["--kp", "0.5", "--ki", "0.1"]),
    ] {
        let mut tracks = Vec::new();
        for chunk in ["100000", "7"] {
            let out = d.join(format!("{orientation}-{chunk}.csv"));
            let mut args = vec![
                "imu",
                "--input",
                p(&log),
                "--out",
                p(&out),
                "--orientation",
                orientation,
                &initial,
                "--chunk-rows",
                chunk,
            ];
            args.extend(&gains);
            ok(&run(&args));
            tracks.push(csv(&out));
        }
        let track = &tracks[0];
        assert_eq!(track.len(), 6000);
        // After 20 s: tilt < 1°, heading < 2° (the known answer, through the command).
        for (row, truth) in track.iter().zip(&rec.truth).skip(2000) {
            let q = DQuat::from_xyzw(row[1], row[2], row[3], row[4]);
            let (t, h) = (
                common::tilt_error(*truth, q).to_degrees(),
                common::heading_error(*truth, q).to_degrees(),
            );
            assert!(
                t < 1.0 && h < 2.0,
                "{orientation}: tilt {t}°, heading {h}° at t = {}",
                row[0]
            );
        }
        // The filter state crosses 7-row chunks exactly (f64).
        for (a, b) in tracks[0].iter().zip(&tracks[1]) {
            assert!(
                max_diff(&a[1..5], &b[1..5]) < 1e-12,
                "{orientation}: {a:?} vs {b:?}"
            );
            assert!(max_diff(a, b) < 1e-6, "{orientation}: {a:?} vs {b:?}");
        }
    }
    // Separate files work too, and a bad sample is named in its file.
    let g = d.join("g.csv");
    let a = d.join("a.csv");
    std::fs::write(&g, "gx,gy,gz\n0,0,0\n0,0,0\nnan,0,0\n").unwrap();
    std::fs::write(&a, "ax,ay,az\n0,0,9.8\n0,0,9.8\n0,0,9.8\n").unwrap();
    let e = err(&run(&[
        "imu",
        "--gyro",
        p(&g),
        "--accel",
        p(&a),
        "--dt",
        "0.01",
        "--out",
        p(&d.join("x.csv")),
        "--orientation",
        "mahony",
    ]));
    assert!(
        e.contains("g.csv: line 4 (data row 3): gyro is not finite"),
        "{e}"
    );
}
