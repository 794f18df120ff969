//! NumPy files as NumPy writes them: Fortran-order arrays, `.npz` archives (fixtures made by
//! `tests/data/make_npz_fixtures.py`).

use std::path::Path;

use crate::{csv, dir, err, f64_bytes, fixture, ok, p, run_cpu};

/// Writes an NPY file by hand in either order: the data given as NumPy lays it out.
fn write_npy_order(path: &Path, descr: &str, fortran: bool, shape: &str, data: &[u8]) {
    let order = if fortran { "True" } else { "False" };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': {order}, 'shape': {shape}, }}");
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

/// `values` (C order, of `dims`) laid out in Fortran order: the first index fastest.
fn to_fortran(values: &[f64], dims: &[usize]) -> Vec<f64> {
    let n = values.len();
    let mut out = vec![0.0; n];
    for (c, &v) in values.iter().enumerate() {
        // The index of C position c, then its Fortran position.
        let (mut rest, mut index) = (c, vec![0; dims.len()]);
        for j in (0..dims.len()).rev() {
            index[j] = rest % dims[j];
            rest /= dims[j];
        }
        let (mut f, mut stride) = (0, 1);
        for j in 0..dims.len() {
            f += index[j] * stride;
            stride *= dims[j];
        }
        out[f] = v;
    }
    out
}

#[test]
fn fortran_order_npy_reads_as_its_c_order_twin() {
    let d = dir("fortran");
    // NumPy's own: np.asfortranarray(v) gives what v gives.
    let q = fixture("quats_f64.npy");
    let rotate = |vectors: &Path, out: &Path| {
        ok(&run_cpu(&[
            "rotate",
            "--quats",
            p(&q),
            "--vectors",
            p(vectors),
            "--out",
            p(out),
        ]));
        csv(out)
    };
    let want = rotate(&fixture("vectors_f64.npy"), &d.join("c.csv"));
    let got = rotate(&fixture("vectors_fortran.npy"), &d.join("f.csv"));
    assert_eq!(want, got);
    // By hand, (N, 3, 3) matrices (three dims), f32 and big-endian f64: each as its C twin.
    // Rotation matrices Rz(a)·Rx(b), row-major.
    let m: Vec<f64> = (0..4)
        .flat_map(|k| {
            let (a, b) = (0.3 + 0.7 * k as f64, 1.1 - 0.4 * k as f64);
            let (ca, sa, cb, sb) = (a.cos(), a.sin(), b.cos(), b.sin());
            [ca, -sa * cb, sa * sb, sa, ca * cb, -ca * sb, 0.0, sb, cb]
        })
        .collect();
    let dims = [4, 3, 3];
    let fm = to_fortran(&m, &dims);
    assert_ne!(m, fm);
    let cases: [(&str, Vec<u8>, Vec<u8>); 3] = [
        ("<f8", f64_bytes(&m), f64_bytes(&fm)),
        (
            "<f4",
            m.iter().flat_map(|&x| (x as f32).to_le_bytes()).collect(),
            fm.iter().flat_map(|&x| (x as f32).to_le_bytes()).collect(),
        ),
        (
            ">f8",
            m.iter().flat_map(|x| x.to_be_bytes()).collect(),
            fm.iter().flat_map(|x| x.to_be_bytes()).collect(),
        ),
    ];
    for (k, (descr, c, f)) in cases.into_iter().enumerate() {
        let (cp, fp) = (d.join(format!("c{k}.npy")), d.join(format!("f{k}.npy")));
        write_npy_order(&cp, descr, false, "(4, 3, 3)", &c);
        write_npy_order(&fp, descr, true, "(4, 3, 3)", &f);
        let mut outs = Vec::new();
        for (name, path) in [("c", &cp), ("f", &fp)] {
            let out = d.join(format!("{name}{k}.csv"));
            ok(&run_cpu(&[
                "convert",
                "--from",
                "matrix",
                "--to",
                "quat",
                "--input",
                p(path),
                "--out",
                p(&out),
            ]));
            outs.push(std::fs::read_to_string(&out).unwrap());
        }
        assert_eq!(outs[0], outs[1], "{descr}");
    }
    // A bad row is numbered as in C order (index 2 of the vectors, whatever the layout).
    let mut v: Vec<f64> = (0..12).map(|k| k as f64).collect();
    v[2 * 3 + 1] = f64::NAN;
    let path = d.join("nan.npy");
    write_npy_order(
        &path,
        "<f8",
        true,
        "(4, 3)",
        &f64_bytes(&to_fortran(&v, &[4, 3])),
    );
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&fixture("quat_single_f64.npy")),
        "--vectors",
        p(&path),
        "--out",
        p(&d.join("n.csv")),
    ]));
    assert!(
        e.contains("nan.npy: data row 3 (index 2): vectors is not finite"),
        "{e}"
    );
    // Over the 1 GiB held in memory: refused before reading, naming the fix (a sparse file).
    let big = d.join("big.npy");
    write_npy_order(&big, "<f8", true, "(44739243, 3)", &[]);
    let f = std::fs::OpenOptions::new().write(true).open(&big).unwrap();
    f.set_len(f.metadata().unwrap().len() + 44739243 * 3 * 8)
        .unwrap();
    drop(f);
    let e = err(&run_cpu(&[
        "rotate",
        "--quats",
        p(&fixture("quat_single_f64.npy")),
        "--vectors",
        p(&big),
        "--out",
        p(&d.join("b.csv")),
    ]));
    assert!(
        e.contains("Fortran order") && e.contains("numpy.ascontiguousarray"),
        "{e}"
    );
    std::fs::remove_file(&big).unwrap();
}

#[test]
fn npz_archives_give_their_named_or_only_array() {
    let d = dir("npz");
    let rotate = |quats: &Path, vectors: &Path, out: &str| {
        let out = d.join(out);
        let o = run_cpu(&[
            "rotate",
            "--quats",
            p(quats),
            "--vectors",
            p(vectors),
            "--out",
            p(&out),
        ]);
        (o, out)
    };
    let (o, want) = rotate(
        &fixture("quats_f64.npy"),
        &fixture("vectors_f64.npy"),
        "want.csv",
    );
    ok(&o);
    let want = std::fs::read_to_string(want).unwrap();
    // np.savez (stored) and np.savez_compressed (deflated), by name; the only array by itself.
    for (k, (quats, vectors)) in [
        ("arrays.npz:quats", "arrays.npz:vectors"),
        (
            "arrays_compressed.npz:quats",
            "arrays_compressed.npz:vectors",
        ),
        ("arrays.npz:quats", "only_compressed.npz"),
    ]
    .into_iter()
    .enumerate()
    {
        let (o, out) = rotate(&fixture(quats), &fixture(vectors), &format!("{k}.csv"));
        ok(&o);
        assert_eq!(
            std::fs::read_to_string(out).unwrap(),
            want,
            "{quats} {vectors}"
        );
    }
    // Refused, naming the arrays: several and no name, a missing name.
    let q = fixture("quats_f64.npy");
    for (vectors, msg) in [
        (
            "arrays.npz",
            "arrays.npz: the archive holds 2 arrays (vectors, quats): name one",
        ),
        (
            "arrays.npz:v",
            "arrays.npz:v: no array \"v\" in the archive (its arrays: vectors, quats)",
        ),
        (
            "nan.npz:vectors",
            "nan.npz:vectors: data row 2 (index 1): vectors is not finite",
        ),
    ] {
        let (o, out) = rotate(&q, &fixture(vectors), "x.csv");
        let e = err(&o);
        assert!(e.contains(msg), "{vectors}: {e}");
        assert!(!out.exists());
    }
    // A corrupt member (a data byte changed in a stored archive) fails its CRC.
    let mut bytes = std::fs::read(fixture("arrays.npz")).unwrap();
    let at = bytes.windows(6).position(|w| w == b"\x93NUMPY").unwrap() + 200;
    bytes[at] ^= 0x40;
    let bad = d.join("bad.npz");
    std::fs::write(&bad, bytes).unwrap();
    let bad_vectors = format!("{}:vectors", p(&bad));
    let e = err(&rotate(&q, Path::new(&bad_vectors), "y.csv").0);
    assert!(e.contains("CRC-32 does not match"), "{e}");
    // An archive is not written.
    let e = err(&rotate(&q, &fixture("vectors_f64.npy"), "z.npz").0);
    assert!(e.contains("an .npz archive is read, not written"), "{e}");
}
