//! The report of `quatflux bench`: one record per operation × backend × size, printed as a
//! table row and written as JSON.

use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;

/// One operation × backend × size.
#[derive(Serialize, Debug)]
pub struct Record {
    pub op: String,
    pub backend: String,
    pub adapter: String,
    pub n: usize,
    pub median_s: f64,
    pub elements_per_s: f64,
    pub bytes_per_element: usize,
    pub gb_per_s: f64,
    pub copy_gb_per_s: f64,
    /// What `fraction_of_ceiling` divides by: host copy bandwidth (CPU rows) or the host↔device
    /// transfer rate (GPU rows, which move every byte across).
    pub ceiling: &'static str,
    pub fraction_of_ceiling: f64,
    pub upload_s: Option<f64>,
    pub kernel_s: Option<f64>,
    pub readback_s: Option<f64>,
    /// The resident kernel's bytes per second over a device copy's of the same bytes (the scan).
    pub kernel_of_device_copy: Option<f64>,
    pub device_copy_gb_per_s: Option<f64>,
    /// The engine's streamed transfers without a kernel (`Gpu::measure_transfer_streamed`).
    pub transfer_gb_per_s: Option<f64>,
    /// One buffer up and back on one thread with fresh staging (`Gpu::measure_transfer`), the
    /// ceiling reported before the streamed one.
    pub single_thread_transfer_gb_per_s: Option<f64>,
}

/// Prints the table's header.
pub fn print_header() {
    println!(
        "\n{:<19} {:>9} {:<4} {:>11} {:>12} {:>9} {:>9}  check",
        "op", "n", "on", "median", "elements/s", "GB/s", "ceiling"
    );
}

/// Prints a record as a table row, with the largest error of its checked runs.
pub fn print_row(record: &Record, worst: f64) {
    println!(
        "{:<19} {:>9} {:<4} {:>9.3}ms {:>12.3e} {:>9.2} {:>8.0}%  max err {worst:.1e}{}",
        record.op,
        record.n,
        record.backend,
        record.median_s * 1e3,
        record.elements_per_s,
        record.gb_per_s,
        100.0 * record.fraction_of_ceiling,
        match (record.upload_s, record.readback_s) {
            (Some(u), Some(r)) => format!(
                "; upload {:.3} ms, kernel {}{}, readback {:.3} ms",
                u * 1e3,
                record
                    .kernel_s
                    .map_or("n/a".to_string(), |k| format!("{:.3} ms", k * 1e3)),
                record
                    .kernel_of_device_copy
                    .map_or(String::new(), |f| format!(
                        " ({:.1}% of device copy)",
                        100.0 * f
                    )),
                r * 1e3
            ),
            _ => String::new(),
        }
    );
}

/// Writes the records as JSON.
pub fn write_json(path: &Path, records: &[Record]) -> Result<()> {
    let text = serde_json::to_string_pretty(records)?;
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    println!("\nwrote {} records to {}", records.len(), path.display());
    Ok(())
}
