//! `quatflux bench`: checked records in JSON.

use crate::{bin, dir, p, run};

/// The sizes the test asks for.
const SIZES: [u64; 2] = [1024, 4096];

/// Writes past the test harness's output capture, so a SKIPPED notice shows.
fn say(msg: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{msg}");
}

/// `a` within 1e-6 relative of `b`.
fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs()
}

/// A positive, finite number under `key`.
fn positive(r: &serde_json::Value, key: &str) -> f64 {
    let x = r[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {r}"));
    assert!(x > 0.0 && x.is_finite(), "{key} = {x}: {r}");
    x
}

/// The values of one record agree with each other: rates from the median time and the bytes
/// moved, the fraction of the ceiling its row names, the GPU time split on GPU rows only.
fn check_values(r: &serde_json::Value) {
    let n = r["n"].as_u64().unwrap() as f64;
    let median = positive(r, "median_s");
    let bytes = r["bytes_per_element"].as_u64().unwrap() as f64;
    assert!(bytes > 0.0, "{r}");
    assert!(
        near(positive(r, "elements_per_s"), n / median),
        "elements_per_s: {r}"
    );
    let gb = positive(r, "gb_per_s");
    assert!(near(gb, n * bytes / median / 1e9), "gb_per_s: {r}");
    let copy = positive(r, "copy_gb_per_s");
    assert!(!r["adapter"].as_str().unwrap().is_empty(), "{r}");
    let split = [
        "upload_s",
        "kernel_s",
        "readback_s",
        "device_copy_gb_per_s",
        "transfer_gb_per_s",
    ];
    let ceiling = match r["backend"].as_str().unwrap() {
        "gpu" => {
            for key in split {
                positive(r, key);
            }
            assert_eq!(r["ceiling"], "host<->device transfer", "{r}");
            positive(r, "transfer_gb_per_s")
        }
        _ => {
            for key in split {
                assert!(r[key].is_null(), "a CPU row has {key}: {r}");
            }
            assert_eq!(r["ceiling"], "host copy", "{r}");
            copy
        }
    };
    assert!(
        near(positive(r, "fraction_of_ceiling"), gb / ceiling),
        "fraction_of_ceiling: {r}"
    );
}

#[test]
fn bench_writes_checked_records_as_json() {
    let d = dir("bench");
    let json = d.join("bench.json");
    // Both backends: the GPU rows come where there is an adapter (the software ones count).
    let o = bin()
        .args([
            "bench",
            "--sizes",
            "1024,4096",
            "--reps",
            "2",
            "--ops",
            "all",
            "--backends",
            "cpu,gpu",
            "--json",
            p(&json),
        ])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("copy bandwidth") && stdout.contains("rotate_each"),
        "{stdout}"
    );
    let records: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let records = records.as_array().unwrap();
    let on_gpu = records.iter().any(|r| r["backend"] == "gpu");
    if !on_gpu {
        assert!(
            std::env::var("QUATFLUX_REQUIRE_GPU").as_deref() != Ok("1"),
            "QUATFLUX_REQUIRE_GPU=1 but the bench wrote no GPU row"
        );
        say("*** SKIPPED: bench GPU rows, no GPU adapter ***");
    }
    // One record per operation, backend and requested size, no other.
    let backends: &[&str] = if on_gpu { &["cpu", "gpu"] } else { &["cpu"] };
    let mut want: Vec<(String, String, u64)> = Vec::new();
    // `all`: the entries generated from the library's table, then the hand-written ones.
    for op in [
        "rotate_each",
        "rotate_each_inverse",
        "compose_each",
        "gyro_to_delta",
        "quat_to_matrix",
        "quat_to_rotvec",
        "rotvec_to_quat",
        "quat_to_axis_angle",
        "axis_angle_to_quat",
        "euler_to_quat",
        "inverse",
        "canonical",
        "magnitude",
        "rotate_all",
        "chain",
        "integrate",
        "imu",
        "relative",
        "angle_between",
        "rotate_vector",
        "transform",
        "mean_groups",
        "align_groups",
    ] {
        for backend in backends {
            for n in SIZES {
                want.push((op.to_string(), backend.to_string(), n));
            }
        }
    }
    let mut got: Vec<(String, String, u64)> = records
        .iter()
        .map(|r| {
            (
                r["op"].as_str().unwrap().to_string(),
                r["backend"].as_str().unwrap().to_string(),
                r["n"].as_u64().unwrap(),
            )
        })
        .collect();
    want.sort();
    got.sort();
    assert_eq!(got, want, "the records' (op, backend, n)");
    assert_eq!(records.len(), SIZES.len() * 23 * backends.len());
    for r in records {
        for key in [
            "op",
            "backend",
            "adapter",
            "n",
            "median_s",
            "elements_per_s",
            "bytes_per_element",
            "gb_per_s",
            "copy_gb_per_s",
        ] {
            assert!(r.get(key).is_some(), "record lacks {key}: {r}");
        }
        check_values(r);
        // An operation moves the same bytes per element whatever the backend and size.
        assert!(
            records
                .iter()
                .filter(|o| o["op"] == r["op"])
                .all(|o| o["bytes_per_element"] == r["bytes_per_element"]),
            "{}: bytes_per_element differs between records",
            r["op"]
        );
    }
    let err = String::from_utf8_lossy(
        &run(&[
            "bench",
            "--ops",
            "nope",
            "--backends",
            "cpu",
            "--sizes",
            "16",
        ])
        .stderr,
    )
    .to_string();
    assert!(err.contains("unknown operation \"nope\""), "{err}");
}
