//! The raw reader on arbitrary bytes, under every row shape the commands read: it must
//! return a row count or an error, never panic, hang or allocate without bound.
#![no_main]

use libfuzzer_sys::fuzz_target;
use quatflux::io::{Format, read_all_for_fuzzing};

fuzz_target!(|data: &[u8]| {
    let _ = read_all_for_fuzzing(Format::Raw(quatflux::io::Dtype::F32), data);
});
