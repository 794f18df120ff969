//! Typed reads and writes (`Source::read_as`, `Sink::write_as`): stored bits kept exactly when
//! the file holds the type asked for, one rounding otherwise, big-endian NPY, CSV parsed straight
//! into `f32`, chunking that changes nothing, and every format written and read back bit-exact.

use std::path::Path;

use quatflux::io::{Dtype, Element, Expect, Format, Sink, Source};

/// An NPY file written by hand (not by `Sink`): `descr` such as `<f4` or `>f8`, `shape` as
/// NumPy prints it, then `data`.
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

fn quats() -> Expect {
    Expect::rows("quaternions", 4)
}

/// Every row of `path`, read as `T` in one call.
fn read_all<T: Element>(path: &Path, expect: &Expect) -> Vec<T> {
    let mut source = Source::open(path, expect, None).unwrap();
    let mut out = Vec::new();
    source.read_as::<T>(usize::MAX, &mut out).unwrap();
    assert_eq!(
        source.read_as::<T>(1, &mut Vec::new()).unwrap(),
        0,
        "at the end"
    );
    out
}

/// `n` f32 values from a fixed-seed generator, of every magnitude, with the edge cases first.
fn f32_values(n: usize) -> Vec<f32> {
    let mut v = vec![
        0.1,
        -0.0,
        1e-45,
        f32::MIN_POSITIVE,
        f32::MAX,
        -f32::MAX,
        f32::from_bits(0x7fc0_1234), // a NaN with a payload
        16777216.0,
    ];
    let mut state = 0x2545_f491_4f6c_dd1du64;
    while v.len() < n {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let x = f32::from_bits(state as u32);
        if x.is_finite() {
            v.push(x);
        }
    }
    v.truncate(n);
    v
}

fn f64_values(n: usize) -> Vec<f64> {
    let mut v = vec![
        0.1,
        -0.0,
        1.0 + 2f64.powi(-24) + 2f64.powi(-52), // just above an f32 tie: rounds up
        1.0 + 2f64.powi(-24),                  // an f32 tie: rounds to even (down)
        f64::MAX,                              // beyond f32: infinity
        5e-324,
    ];
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    while v.len() < n {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let x = f64::from_bits(state);
        if x.is_finite() {
            v.push(x);
        }
    }
    v.truncate(n);
    v
}

fn bits32(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn bits64(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn an_f32_npy_read_as_f32_gives_the_stored_bits() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("q.npy");
    let want = f32_values(40);
    write_npy(&path, "<f4", "(10, 4)", bytemuck::cast_slice(&want));
    let got = read_all::<f32>(&path, &quats());
    assert_eq!(bits32(&got), bits32(&want));
    // As f64 the same values, widened exactly (the NaN stays a NaN).
    let wide = read_all::<f64>(&path, &quats());
    for (w, x) in wide.iter().zip(&want) {
        assert!(w.to_bits() == (*x as f64).to_bits() || (w.is_nan() && x.is_nan()));
    }
}

#[test]
fn an_f64_npy_read_as_f32_rounds_once() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("q.npy");
    let stored = f64_values(40);
    write_npy(&path, "<f8", "(10, 4)", bytemuck::cast_slice(&stored));
    let got = read_all::<f32>(&path, &quats());
    let want: Vec<f32> = stored.iter().map(|&x| x as f32).collect();
    assert_eq!(bits32(&got), bits32(&want));
    assert_eq!(got[2], 1.0 + 2f32.powi(-23));
    assert_eq!(got[3], 1.0);
    assert_eq!(got[4], f32::INFINITY);
    assert_eq!(bits64(&read_all::<f64>(&path, &quats())), bits64(&stored));
}

#[test]
fn big_endian_npy_reads_as_both_types() {
    let d = tempfile::tempdir().unwrap();
    let narrow = f32_values(12);
    let wide = f64_values(12);
    let p4 = d.path().join("be4.npy");
    let be4: Vec<u8> = narrow.iter().flat_map(|x| x.to_be_bytes()).collect();
    write_npy(&p4, ">f4", "(3, 4)", &be4);
    let p8 = d.path().join("be8.npy");
    let be8: Vec<u8> = wide.iter().flat_map(|x| x.to_be_bytes()).collect();
    write_npy(&p8, ">f8", "(3, 4)", &be8);

    assert_eq!(bits32(&read_all::<f32>(&p4, &quats())), bits32(&narrow));
    let as_f64: Vec<u64> = narrow.iter().map(|&x| (x as f64).to_bits()).collect();
    let got = read_all::<f64>(&p4, &quats());
    // The NaN with a payload widens to a NaN; every other value exactly.
    for ((g, w), x) in got.iter().zip(&as_f64).zip(&narrow) {
        assert!(g.to_bits() == *w || (g.is_nan() && x.is_nan()), "{g} {x}");
    }
    assert_eq!(bits64(&read_all::<f64>(&p8, &quats())), bits64(&wide));
    let want: Vec<f32> = wide.iter().map(|&x| x as f32).collect();
    assert_eq!(bits32(&read_all::<f32>(&p8, &quats())), bits32(&want));
}

#[test]
fn csv_fields_parse_straight_into_f32() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("v.csv");
    // 1 + 2^-24 + 1e-30: through f64 it becomes the tie 1 + 2^-24, then 1.0 in f32; parsed
    // straight, it is above the tie and rounds up.
    let fields = [
        "0.1",
        "16777217",
        "3.4028235e38",
        "1e-45",
        "1.000000059604644775390625000001",
        "-7.038531e-26",
        "3.4028236e38",
        "0.30000001192092896",
        "2.5e-45",
    ];
    let mut text = String::from("a,b,c\n");
    for row in fields.chunks(3) {
        text += &row.join(",");
        text += "\n";
    }
    std::fs::write(&path, text).unwrap();
    let got = read_all::<f32>(&path, &Expect::rows("vectors", 3));
    let want: Vec<f32> = fields.iter().map(|s| s.parse::<f32>().unwrap()).collect();
    assert_eq!(bits32(&got), bits32(&want));
    let via_f64 = fields[4].parse::<f64>().unwrap() as f32;
    assert_ne!(got[4], via_f64, "no double rounding");
    assert_eq!(got[4], 1.0 + 2f32.powi(-23));
    assert_eq!(got[3].to_bits(), 1, "the smallest subnormal");
    let wide = read_all::<f64>(&path, &Expect::rows("vectors", 3));
    let want: Vec<f64> = fields.iter().map(|s| s.parse::<f64>().unwrap()).collect();
    assert_eq!(bits64(&wide), bits64(&want));
}

#[test]
fn a_bad_csv_field_names_its_place_whatever_the_type() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("v.csv");
    std::fs::write(&path, "x,y,z\n1,2,3\n4,abc,6\n").unwrap();
    let expect = Expect::rows("vectors", 3);
    let mut narrow = Vec::<f32>::new();
    let mut source = Source::open(&path, &expect, None).unwrap();
    let e = source.read_as(10, &mut narrow).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: line 3 (data row 2), column y: \"abc\" is not a number",
            path.display()
        )
    );
    assert_eq!(e.row, Some(1));
    let mut wide = Vec::<f64>::new();
    let mut source = Source::open(&path, &expect, None).unwrap();
    assert_eq!(source.read(10, &mut wide).unwrap_err(), e);
}

#[test]
fn a_binary_file_shorter_than_it_says_fails_at_its_row_whatever_the_type() {
    let bytes: Vec<u8> = (0..48).collect();
    for dtype in [Dtype::F32, Dtype::F64] {
        // The reader ends at 40 of the 48 bytes the length promises.
        let open = || {
            let reader = Box::new(std::io::Cursor::new(bytes[..40].to_vec()));
            Source::from_reader(
                Path::new("v.raw"),
                reader,
                48,
                Format::Raw(dtype),
                &Expect::rows("vectors", 3),
                None,
            )
            .unwrap()
        };
        let (mut narrow, mut wide) = (Vec::<f32>::new(), Vec::<f64>::new());
        let mut a = open();
        let rows = 48 / (3 * dtype.size());
        assert_eq!(a.read_as(rows - 1, &mut narrow).unwrap(), rows - 1);
        let e = a.read_as(1, &mut narrow).unwrap_err();
        assert_eq!(e.row, Some(rows as u64 - 1));
        assert!(e.to_string().contains("truncated or unreadable"), "{e}");
        assert!(narrow.is_empty(), "nothing half read is handed back");
        let mut b = open();
        b.read(rows - 1, &mut wide).unwrap();
        assert_eq!(b.read(1, &mut wide).unwrap_err(), e);
    }
}

/// Reads `path` in chunks of `chunk` rows as `T`, checking each chunk's length and that a
/// buffer of the right capacity is reused rather than reallocated.
fn read_chunked<T: Element>(path: &Path, expect: &Expect, chunk: usize) -> Vec<T> {
    let mut source = Source::open(path, expect, None).unwrap();
    let mut buf = Vec::with_capacity(chunk * source.width());
    let start = buf.as_ptr();
    let mut all = Vec::new();
    loop {
        let n = source.read_as::<T>(chunk, &mut buf).unwrap();
        assert_eq!(buf.len(), n * source.width());
        assert_eq!(buf.as_ptr(), start, "the buffer is reused");
        if n == 0 {
            break;
        }
        assert!(n <= chunk);
        all.extend_from_slice(&buf);
    }
    assert_eq!(source.rows_read() as usize * source.width(), all.len());
    all
}

#[test]
fn chunked_reads_give_the_values_of_one_read() {
    let d = tempfile::tempdir().unwrap();
    let narrow = f32_values(23 * 4);
    let npy4 = d.path().join("q4.npy");
    write_npy(&npy4, "<f4", "(23, 4)", bytemuck::cast_slice(&narrow));
    let npy8 = d.path().join("q8.npy");
    let be8: Vec<u8> = f64_values(23 * 4)
        .iter()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    write_npy(&npy8, ">f8", "(23, 4)", &be8);
    let raw = d.path().join("q.f32");
    std::fs::write(&raw, bytemuck::cast_slice(&narrow)).unwrap();
    let csv = d.path().join("q.csv");
    let mut text = String::from("x,y,z,w\n");
    for row in f64_values(23 * 4).chunks(4) {
        let row: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
        text += &row.join(",");
        text += "\n";
    }
    std::fs::write(&csv, text).unwrap();
    for path in [&npy4, &npy8, &raw, &csv] {
        let one32 = read_all::<f32>(path, &quats());
        let one64 = read_all::<f64>(path, &quats());
        assert_eq!(one32.len(), 23 * 4);
        for chunk in [1, 2, 7, 23, 24] {
            let got = read_chunked::<f32>(path, &quats(), chunk);
            assert_eq!(
                bits32(&got),
                bits32(&one32),
                "{} by {chunk}",
                path.display()
            );
            let got = read_chunked::<f64>(path, &quats(), chunk);
            assert_eq!(
                bits64(&got),
                bits64(&one64),
                "{} by {chunk}",
                path.display()
            );
        }
    }
}

fn header() -> Vec<String> {
    ["x", "y", "z", "w"].map(String::from).to_vec()
}

/// Writes `values` to `path` as `T` in precision `dtype`, in two chunks.
fn write_file<T: Element>(path: &Path, dtype: Dtype, values: &[T]) {
    let mut sink = Sink::create(path, &header(), &[4], dtype).unwrap();
    let (a, b) = values.split_at(values.len() / 8 * 4);
    sink.write_as(a).unwrap();
    sink.write_as(b).unwrap();
    assert_eq!(sink.finish().unwrap() as usize, values.len() / 4);
}

#[test]
fn write_as_round_trips_bit_exact_in_every_format() {
    let d = tempfile::tempdir().unwrap();
    // Finite values: a CSV NaN reads back as NaN, not its payload.
    let narrow: Vec<f32> = f32_values(40).into_iter().filter(|x| !x.is_nan()).collect();
    let narrow = &narrow[..36];
    let wide = &f64_values(40)[..36];
    for name in ["a.npy", "a.f32", "a.csv"] {
        let path = d.path().join(name);
        write_file(&path, Dtype::F32, narrow);
        assert_eq!(
            bits32(&read_all::<f32>(&path, &quats())),
            bits32(narrow),
            "{name}"
        );
    }
    for name in ["b.npy", "b.f64", "b.csv"] {
        let path = d.path().join(name);
        write_file(&path, Dtype::F64, wide);
        assert_eq!(
            bits64(&read_all::<f64>(&path, &quats())),
            bits64(wide),
            "{name}"
        );
    }
    // NPY and raw bytes are the values' own.
    let raw = std::fs::read(d.path().join("a.f32")).unwrap();
    assert_eq!(raw, bytemuck::cast_slice::<f32, u8>(narrow));
    let raw = std::fs::read(d.path().join("b.f64")).unwrap();
    assert_eq!(raw, bytemuck::cast_slice::<f64, u8>(wide));
    let npy = std::fs::read(d.path().join("a.npy")).unwrap();
    assert_eq!(
        &npy[npy.len() - 36 * 4..],
        bytemuck::cast_slice::<f32, u8>(narrow)
    );
    assert!(String::from_utf8_lossy(&npy[..128]).contains("'descr': '<f4'"));
}

#[test]
fn an_f32_csv_holds_the_shortest_text_of_each_f32() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("a.csv");
    write_file(
        &path,
        Dtype::F32,
        &[0.1f32, 1e-45, 3.4028235e38, 16777216.0],
    );
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, "x,y,z,w\n0.1,1e-45,3.4028235e38,16777216.0\n");
    // f32 values in an f64 CSV: still the f32's own shortest text (the values hold no more).
    write_file(
        &path,
        Dtype::F64,
        &[0.1f32, 1e-45, 3.4028235e38, 16777216.0],
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    // f64 values in an f32 CSV are rounded once, then written as the f32.
    write_file(
        &path,
        Dtype::F32,
        &[0.1f64, 1e-45, 3.4028235e38, 16777217.0],
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    write_file(
        &path,
        Dtype::F64,
        &[0.1f64, 1e-300, 0.30000000000000004, 2.0],
    );
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        "x,y,z,w\n0.1,1e-300,0.30000000000000004,2.0\n"
    );
}

#[test]
fn write_as_converts_to_the_file_dtype() {
    let d = tempfile::tempdir().unwrap();
    let wide = &f64_values(40)[..36];
    // f64 values into f32 files: rounded once.
    for name in ["c.npy", "c.f32"] {
        let path = d.path().join(name);
        write_file(&path, Dtype::F32, wide);
        let want: Vec<f32> = wide.iter().map(|&x| x as f32).collect();
        assert_eq!(
            bits32(&read_all::<f32>(&path, &quats())),
            bits32(&want),
            "{name}"
        );
    }
    // f32 values into f64 files: widened exactly.
    let narrow = &f32_values(40)[8..];
    for name in ["d.npy", "d.f64"] {
        let path = d.path().join(name);
        write_file(&path, Dtype::F64, narrow);
        let want: Vec<f64> = narrow.iter().map(|&x| x as f64).collect();
        assert_eq!(
            bits64(&read_all::<f64>(&path, &quats())),
            bits64(&want),
            "{name}"
        );
    }
}
