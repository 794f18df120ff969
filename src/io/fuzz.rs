//! The readers on arbitrary bytes, for the fuzz targets (`fuzz/`) and their stable twin in the
//! tests (`tests/fuzz_inputs.rs`).

use std::io::Read;
use std::path::Path;

use super::{Expect, FileError, Format, Source};

/// Reads `data` as a file of `format` under each of the row shapes the commands read, to the
/// end, in chunks read alternately as `f64` and `f32`, returning the rows each gave or its error.
/// Whatever the bytes, this must return, never panic or allocate without bound.
#[doc(hidden)]
pub fn read_all_for_fuzzing(format: Format, data: &[u8]) -> Vec<Result<u64, FileError>> {
    let expects = [
        Expect::rows("vectors", 3),
        Expect {
            what: "quaternions".into(),
            dims: vec![Some(4)],
            single: true,
            columns: Vec::new(),
            exact_case: false,
        },
        Expect {
            what: "matrices".into(),
            dims: vec![Some(3), Some(3)],
            single: false,
            columns: Vec::new(),
            exact_case: false,
        },
        Expect {
            what: "chains".into(),
            dims: vec![None, Some(4)],
            single: false,
            columns: Vec::new(),
            exact_case: false,
        },
        Expect {
            what: "columns".into(),
            dims: vec![None],
            single: false,
            columns: Vec::new(),
            exact_case: false,
        },
    ];
    let path = Path::new("fuzz-input");
    expects
        .iter()
        .map(|expect| {
            let reader: Box<dyn Read + Send> = Box::new(std::io::Cursor::new(data.to_vec()));
            let mut source = Source::from_reader(
                path,
                reader,
                data.len() as u64,
                format,
                expect,
                (matches!(format, Format::Raw(_)) && expect.dims.contains(&None))
                    .then_some(&[-1, 2, 4][..]),
            )?;
            let (mut wide, mut narrow) = (Vec::<f64>::new(), Vec::<f32>::new());
            loop {
                let read = if source.rows_read() % 2000 < 1000 {
                    let n = source.read(1000, &mut wide)?;
                    assert_eq!(wide.len(), n * source.width());
                    n
                } else {
                    let n = source.read_as(1000, &mut narrow)?;
                    assert_eq!(narrow.len(), n * source.width());
                    n
                };
                if read == 0 {
                    break;
                }
            }
            Ok(source.rows_read())
        })
        .collect()
}
