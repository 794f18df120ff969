//! Host copies into mapped staging and out of mapped readback, split over the rayon threads
//! when a copy is large enough to gain: one thread moves ~6–12 GB/s into write-combining
//! memory, well under one PCIe direction, so the engine's transfers would be bound by it.

use rayon::prelude::*;

/// Bytes below which one thread copies: under it, waking the pool costs more than it gains
/// (`examples/host_copy_speed.rs` on the shared 2-core test machine, lavapipe's mapped memory:
/// at 256 KiB two threads were half as fast as one, 44 → 22 GB/s; from 512 KiB to 1 MiB twice as
/// fast; see docs/benchmarks.md). 1 MiB keeps small calls off the pool with a margin.
pub(crate) const PARALLEL_MIN: usize = 1 << 20;
/// Bytes of one thread's piece at least.
const PIECE_MIN: usize = 256 << 10;

/// Bytes per piece for a copy of `len` bytes on the current rayon pool (`len` when one thread
/// copies).
fn piece(len: usize) -> usize {
    if len < PARALLEL_MIN {
        return len.max(1);
    }
    let threads = rayon::current_num_threads().max(1);
    let pieces = (len / PIECE_MIN).clamp(1, threads);
    // A multiple of 64 bytes, so that no cache line is written by two threads.
    len.div_ceil(pieces).next_multiple_of(64)
}

/// A write-only view of mapped memory handed to another thread. wgpu's `WriteOnly<[u8]>` is
/// a `&mut [u8]` that may only be written; its `Send` impl misses `?Sized`, so a slice view is
/// not `Send` though the `&mut [u8]` it stands for is.
struct Piece<'a>(wgpu::WriteOnly<'a, [u8]>);

// SAFETY: a `WriteOnly<'a, [u8]>` has the exclusive access of a `&'a mut [u8]`, which is Send;
// the pieces are disjoint (split_at), so no two threads write the same bytes.
unsafe impl Send for Piece<'_> {}

/// Copies `src` into the mapped `dst` (of the same length), on several threads when large.
pub(crate) fn copy_in(dst: wgpu::WriteOnly<'_, [u8]>, src: &[u8]) {
    copy_in_pieces(dst, src, piece(src.len()));
}

/// [`copy_in`] in pieces of `size` bytes, one rayon task each.
pub(crate) fn copy_in_pieces(dst: wgpu::WriteOnly<'_, [u8]>, src: &[u8], size: usize) {
    let mut dst = dst;
    let size = size.max(1);
    if size >= src.len() {
        dst.copy_from_slice(src);
        return;
    }
    let mut parts = Vec::with_capacity(src.len().div_ceil(size));
    let mut rest = src;
    while rest.len() > size {
        let (head, tail) = dst.split_at(size);
        parts.push((Piece(head), &rest[..size]));
        dst = tail;
        rest = &rest[size..];
    }
    parts.push((Piece(dst), rest));
    parts
        .into_par_iter()
        .for_each(|(mut d, s)| d.0.copy_from_slice(s));
}

/// Copies the mapped `src` into `dst` (of the same length), on several threads when large.
pub(crate) fn copy_out(dst: &mut [u8], src: &[u8]) {
    copy_out_pieces(dst, src, piece(src.len()));
}

/// [`copy_out`] in pieces of `size` bytes, one rayon task each.
pub(crate) fn copy_out_pieces(dst: &mut [u8], src: &[u8], size: usize) {
    assert_eq!(dst.len(), src.len(), "copy_out: lengths differ");
    let size = size.max(1);
    if size >= src.len() {
        dst.copy_from_slice(src);
        return;
    }
    dst.par_chunks_mut(size)
        .zip(src.par_chunks(size))
        .for_each(|(d, s)| d.copy_from_slice(s));
}

#[cfg(test)]
mod tests {
    use super::{PARALLEL_MIN, copy_out, piece};

    #[test]
    fn pieces_cover_a_copy_and_small_copies_stay_on_one_thread() {
        assert_eq!(piece(0), 1);
        assert_eq!(piece(PARALLEL_MIN - 1), PARALLEL_MIN - 1);
        for len in [PARALLEL_MIN, PARALLEL_MIN + 3, 7 << 20, (32 << 20) + 12] {
            let p = piece(len);
            assert!(p.is_multiple_of(64) && p > 0, "{len}: {p}");
            assert!(
                len.div_ceil(p) <= rayon::current_num_threads().max(1),
                "{len}"
            );
        }
        // Every byte copied, in place, at an odd length over several pieces.
        let len = (3 << 20) + 13;
        let src: Vec<u8> = (0..len).map(|i| (i * 31 % 251) as u8).collect();
        let mut dst = vec![0u8; len];
        copy_out(&mut dst, &src);
        assert!(dst == src);
    }
}
