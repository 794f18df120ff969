//! NPY arrays of integers (what `np.save(df.index.asi8)` or `t.astype(np.int64)` writes): read
//! as floats through `Source::read_as` (rounded once) and exactly through
//! `Source::read_integers`; 1-D arrays of one value per row.

use std::path::{Path, PathBuf};

use quatflux::io::{Expect, Source};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quatflux-npyint-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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

/// Epoch nanoseconds 10 ms apart with odd nanoseconds, beyond 2^53 (f64 keeps 256 ns there).
fn stamps(n: usize) -> Vec<i64> {
    (0..n as i64)
        .map(|k| 1_700_000_000_000_000_001 + k * 10_000_037)
        .collect()
}

fn times() -> Expect {
    Expect::named("timestamps", &[&["t"]])
}

/// All integers of `source`, read `chunk` at a time.
fn integers(source: &mut Source, chunk: usize) -> Vec<i64> {
    let (mut all, mut buf) = (Vec::new(), Vec::new());
    while source.read_integers(chunk, &mut buf).unwrap() > 0 {
        all.extend_from_slice(&buf);
    }
    all
}

#[test]
fn int64_stamps_are_read_exactly_and_as_floats_rounded_once() {
    let d = dir("i8");
    let t = stamps(1000);
    let le: Vec<u8> = t.iter().flat_map(|x| x.to_le_bytes()).collect();
    let be: Vec<u8> = t.iter().flat_map(|x| x.to_be_bytes()).collect();
    let u: Vec<u8> = t.iter().flat_map(|&x| (x as u64).to_le_bytes()).collect();
    for (name, descr, shape, data) in [
        ("flat.npy", "<i8", "(1000,)", &le),
        ("column.npy", "<i8", "(1000, 1)", &le),
        ("big.npy", ">i8", "(1000,)", &be),
        ("unsigned.npy", "<u8", "(1000,)", &u),
    ] {
        let path = d.join(name);
        write_npy(&path, descr, shape, data);
        let mut s = Source::open(&path, &times(), None).unwrap();
        assert!(s.is_integer(0), "{name}");
        assert_eq!(s.rows(), Some(1000));
        assert_eq!(integers(&mut s, 333), t, "{name}");
        // As floats: each rounded once to f64 (to a multiple of 256 ns here).
        let mut s = Source::open(&path, &times(), None).unwrap();
        let mut f = Vec::new();
        assert_eq!(s.read(2000, &mut f).unwrap(), 1000);
        let want: Vec<f64> = t.iter().map(|&x| x as f64).collect();
        assert_eq!(f, want, "{name}");
        assert!(f.iter().zip(&t).any(|(a, b)| *a as i64 != *b));
        let mut g = Vec::<f32>::new();
        let mut s = Source::open(&path, &times(), None).unwrap();
        s.read_as(2000, &mut g).unwrap();
        assert_eq!(g[7], t[7] as f32);
    }
    // Smaller integers, signed, read back with their sign.
    let small: Vec<i32> = vec![-5, 0, 7, i32::MIN, i32::MAX];
    let path = d.join("i4.npy");
    let bytes: Vec<u8> = small.iter().flat_map(|x| x.to_le_bytes()).collect();
    write_npy(&path, "<i4", "(5, 1)", &bytes);
    let mut s = Source::open(&path, &times(), None).unwrap();
    let want: Vec<i64> = small.iter().map(|&x| x.into()).collect();
    assert_eq!(integers(&mut s, 2), want);
    let path = d.join("i2.npy");
    let bytes: Vec<u8> = [-2i16, 300].iter().flat_map(|x| x.to_be_bytes()).collect();
    write_npy(&path, ">i2", "(2,)", &bytes);
    let mut s = Source::open(&path, &times(), None).unwrap();
    assert_eq!(integers(&mut s, 10), vec![-2, 300]);
    let path = d.join("u1.npy");
    write_npy(&path, "|u1", "(3,)", &[0, 200, 255]);
    let mut s = Source::open(&path, &times(), None).unwrap();
    assert_eq!(integers(&mut s, 10), vec![0, 200, 255]);
    // An unsigned value beyond i64 is refused by its row; as a float it reads.
    let path = d.join("huge.npy");
    let bytes: Vec<u8> = [1u64, u64::MAX]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    write_npy(&path, "<u8", "(2,)", &bytes);
    let mut s = Source::open(&path, &times(), None).unwrap();
    let e = s
        .read_integers(10, &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("data row 2 (index 1)") && e.contains("beyond a 64-bit integer"),
        "{e}"
    );
    let mut s = Source::open(&path, &times(), None).unwrap();
    let mut f = Vec::new();
    s.read(10, &mut f).unwrap();
    assert_eq!(f, vec![1.0, u64::MAX as f64]);
}

#[test]
fn float_and_integer_arrays_say_what_they_hold() {
    let d = dir("kinds");
    let path = d.join("t.npy");
    let bytes: Vec<u8> = [0.0f64, 0.01, 0.02]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    // A 1-D float array of one value per row: what `np.save(t)` writes.
    write_npy(&path, "<f8", "(3,)", &bytes);
    let mut s = Source::open(&path, &times(), None).unwrap();
    assert!(!s.is_integer(0));
    let e = s
        .read_integers(10, &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(e.contains("integers are read from"), "{e}");
    let mut f = Vec::new();
    assert_eq!(s.read(10, &mut f).unwrap(), 3);
    assert_eq!(f, vec![0.0, 0.01, 0.02]);
    // A 1-D array is not taken for rows of more than one value.
    let e = Source::open(&path, &Expect::vectors("vectors", ""), None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("shape (3,) does not fit vectors"), "{e}");
    // Integer vectors (numpy's int32 fixture, `(v * 100).astype(np.int32)`) read as floats:
    // the values numpy truncated.
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/npy");
    let expect = Expect::vectors("vectors", "");
    let mut ints = Source::open(&fixtures.join("vectors_int32.npy"), &expect, None).unwrap();
    let mut floats = Source::open(&fixtures.join("vectors_f64.npy"), &expect, None).unwrap();
    assert!(ints.is_integer(2) && !ints.is_integer(3));
    let (mut a, mut b) = (Vec::new(), Vec::new());
    assert_eq!(ints.read(100, &mut a).unwrap(), 5);
    floats.read(100, &mut b).unwrap();
    let want: Vec<f64> = b.iter().map(|x| (x * 100.0).trunc()).collect();
    assert_eq!(a, want);
    // Rows of three integers are not timestamps: read_integers takes one value per row.
    let mut ints = Source::open(&fixtures.join("vectors_int32.npy"), &expect, None).unwrap();
    assert!(ints.read_integers(10, &mut Vec::new()).is_err());
}
