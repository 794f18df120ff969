//! What the bench files share.

/// Row counts to bench: 2^10 … 2^24 under `cargo bench`, 2^10 when `cargo test --all-targets`
/// runs a bench once as a test (no `--bench` argument); QUATFLUX_BENCH_SIZES (comma-separated)
/// overrides both.
pub fn sizes() -> Vec<usize> {
    if let Ok(list) = std::env::var("QUATFLUX_BENCH_SIZES") {
        return list
            .split(',')
            .filter_map(|s| s.trim().parse().ok())
            .collect();
    }
    if std::env::args().any(|a| a == "--bench") {
        vec![1 << 10, 1 << 14, 1 << 18, 1 << 22, 1 << 24]
    } else {
        vec![1 << 10]
    }
}
