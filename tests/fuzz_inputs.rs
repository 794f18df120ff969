//! The stable-Rust twin of the fuzz targets (`fuzz/`, run with `cargo +nightly fuzz run
//! npy_reader`): the readers on mutated copies of the seed files must return an error or rows,
//! never panic; the unmutated seeds must read.

use proptest::prelude::*;
use quatflux::io::{Dtype, Format, read_all_for_fuzzing};

fn seeds(target: &str) -> Vec<Vec<u8>> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files.iter().map(|f| std::fs::read(f).unwrap()).collect()
}

/// A seed changed by up to 8 edits: a byte set, a byte inserted, a cut.
fn mutated(seeds: Vec<Vec<u8>>) -> impl Strategy<Value = Vec<u8>> {
    let n = seeds.len();
    (
        0..n,
        prop::collection::vec((0u8..3, any::<prop::sample::Index>(), any::<u8>()), 0..8),
    )
        .prop_map(move |(i, edits)| {
            let mut data = seeds[i].clone();
            for (kind, at, byte) in edits {
                if data.is_empty() {
                    data.push(byte);
                    continue;
                }
                let at = at.index(data.len());
                match kind {
                    0 => data[at] = byte,
                    1 => data.insert(at, byte),
                    _ => data.truncate(at),
                }
            }
            data
        })
}

#[test]
fn the_seeds_themselves_read() {
    let npy = seeds("npy_reader");
    let read = npy
        .iter()
        .filter(|s| {
            read_all_for_fuzzing(Format::Npy, s)
                .iter()
                .any(Result::is_ok)
        })
        .count();
    // All but the object seed and the regression inputs the fuzzer found are arrays of numbers
    // (floats in C or Fortran order, and int32).
    let regressions = std::fs::read_dir(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds/npy_reader"),
    )
    .unwrap()
    .filter(|e| {
        e.as_ref()
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with("regression")
    })
    .count();
    assert!(regressions >= 1);
    assert_eq!(read, npy.len() - 1 - regressions);
    for s in seeds("csv_reader") {
        assert!(
            read_all_for_fuzzing(Format::Csv, &s)
                .last()
                .is_some_and(|r| r.is_ok() || s.starts_with(b"a,b"))
        );
    }
    let raw = seeds("raw_reader");
    assert!(read_all_for_fuzzing(Format::Raw(Dtype::F32), &raw[0])[0].is_err()); // 32 bytes: not rows of 3
    assert_eq!(
        read_all_for_fuzzing(Format::Raw(Dtype::F32), &raw[0])[1],
        Ok(2)
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn mutated_npy_never_panics(data in mutated(seeds("npy_reader"))) {
        for r in read_all_for_fuzzing(Format::Npy, &data) {
            if let Err(e) = r {
                prop_assert!(e.to_string().starts_with("fuzz-input: "), "{e}");
            }
        }
    }

    #[test]
    fn mutated_csv_never_panics(data in mutated(seeds("csv_reader"))) {
        for r in read_all_for_fuzzing(Format::Csv, &data) {
            if let Err(e) = r {
                prop_assert!(e.to_string().starts_with("fuzz-input: "), "{e}");
            }
        }
    }

    #[test]
    fn arbitrary_raw_bytes_never_panic(data in prop::collection::vec(any::<u8>(), 0..200)) {
        let results = read_all_for_fuzzing(Format::Raw(Dtype::F32), &data);
        // Rows of 3 floats (12 bytes) read exactly when the size is a multiple of 12.
        prop_assert_eq!(results[0].is_ok(), data.len() % 12 == 0);
    }
}
