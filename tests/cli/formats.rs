//! NPY and raw float files: NumPy-written fixtures (expected values from scipy,
//! `tests/data/make_npy_fixtures.py`), shapes, and every bad NPY file refused by name.

use std::path::Path;

use crate::{
    bin, csv, dir, err, f32_bytes, f64_bytes, fixture, max_diff, npy, ok, only, p, run_cpu,
    write_npy,
};

#[test]
fn numpy_files_rotate_as_scipy_does_in_the_input_precision() {
    let d = dir("npy");
    // f64 in, f64 out.
    let out = d.join("r.npy");
    ok(&run_cpu(&[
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
    ok(&run_cpu(&[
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
    ok(&run_cpu(&[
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
    ok(&run_cpu(&[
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
    ok(&run_cpu(&[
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
    ok(&run_cpu(&[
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
    ok(&run_cpu(&[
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
    let e = err(&run_cpu(&[
        "chain",
        "--quats",
        p(&cf),
        "--out",
        p(&d.join("c.csv")),
    ]));
    assert!(e.contains("chain.f32") && e.contains("--shape"), "{e}");
    ok(&run_cpu(&[
        "chain",
        "--quats",
        p(&cf),
        "--out",
        p(&d.join("c.csv")),
        "--shape=-1,2,4",
    ]));
    assert_eq!(csv(&d.join("c.csv")).len(), 3);
    let e = err(&run_cpu(&[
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
    let e = err(&run_cpu(&[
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

/// How a bad vectors file comes about.
enum Made {
    /// No file at all.
    Missing,
    /// These bytes.
    Bytes(&'static [u8]),
    /// The good fixture's first bytes.
    Head(usize),
    /// The good fixture less its last bytes.
    CutTail(usize),
    /// The good fixture and this many zero bytes after it.
    Append(usize),
    /// The good fixture with these bytes written at this offset.
    Patch(usize, &'static [u8]),
    /// A well-formed `<f8` file of shape (2, 3) holding these values.
    Rows(&'static [f64]),
    /// A NumPy-written fixture of that name (tests/data/npy).
    Fixture,
}

/// The file a good vectors fixture is changed from.
const GOOD_VECTORS: &str = "vectors_f64.npy";

/// Bad vectors files: (name, how it is made, the output asked for, what the message says).
const BAD_NPY: &[(&str, Made, &str, &str)] = &[
    ("missing.npy", Made::Missing, "out.csv", "cannot open"),
    ("empty.npy", Made::Bytes(b""), "out.csv", "empty"),
    (
        "text.npy",
        Made::Bytes(b"x,y,z\n1,2,3\n"),
        "out.csv",
        "not an NPY file",
    ),
    ("truncated.npy", Made::CutTail(8), "out.csv", "truncated"),
    ("short_header.npy", Made::Head(40), "out.csv", "truncated"),
    ("long.npy", Made::Append(8), "out.csv", "past the end"),
    (
        "bad_length.npy",
        Made::Patch(8, &[0xff, 0xff]),
        "out.csv",
        "truncated",
    ),
    (
        "garbled.npy",
        Made::Patch(20, b"@@@@@@@@@@"),
        "out.csv",
        "corrupt NPY header",
    ),
    // A dtype that is not read (integers are: tests/npy_integers.rs): complex64, patched into
    // the good file's header (`{'descr': '<f8'` → `'<c8'`, 8 bytes a value either way).
    (
        "complex.npy",
        Made::Patch(21, b"<c8"),
        "out.csv",
        "unsupported dtype '<c8'",
    ),
    (
        "object.npy",
        Made::Fixture,
        "out.csv",
        "pickled object array",
    ),
    // A shape that does not fit: quaternions given where vectors are read.
    (
        "quats_f64.npy",
        Made::Fixture,
        "out.csv",
        "shape (5, 4) does not fit vectors: expected (N, 3)",
    ),
    // NaN in an NPY file: named by its data row, counted from 1, and its 0-based index.
    (
        "nan.npy",
        Made::Rows(&[1.0, 2.0, 3.0, 4.0, f64::NAN, 6.0]),
        "o.npy",
        "nan.npy: data row 2 (index 1): vectors is not finite",
    ),
];

#[test]
fn bad_npy_files_are_named_and_refused() {
    let d = dir("badnpy");
    let q = fixture("quat_single_f64.npy");
    let good = std::fs::read(fixture(GOOD_VECTORS)).unwrap();
    let mut made = Vec::new();
    for (name, how, out, want) in BAD_NPY {
        let path = match how {
            Made::Fixture => fixture(name),
            _ => d.join(name),
        };
        let bytes = match how {
            Made::Missing | Made::Fixture => None,
            Made::Bytes(b) => Some(b.to_vec()),
            Made::Head(k) => Some(good[..*k].to_vec()),
            Made::CutTail(k) => Some(good[..good.len() - k].to_vec()),
            Made::Append(k) => Some([&good[..], &vec![0u8; *k]].concat()),
            Made::Patch(at, b) => {
                let mut g = good.clone();
                g[*at..at + b.len()].copy_from_slice(b);
                Some(g)
            }
            Made::Rows(values) => {
                write_npy(&path, "<f8", "(2, 3)", &f64_bytes(values));
                made.push(*name);
                None
            }
        };
        if let Some(b) = bytes {
            std::fs::write(&path, b).unwrap();
            made.push(*name);
        }
        let out = d.join(out);
        let e = err(&run_cpu(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(&path),
            "--out",
            p(&out),
        ]));
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
        assert!(!out.exists(), "{name}: an output was written");
    }
    only(&d, &made);
}
