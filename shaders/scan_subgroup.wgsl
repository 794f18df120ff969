// The prefix-product passes' block step on subgroup operations, appended after scan_common.wgsl
// where the device has wgpu::Features::SUBGROUP (naga takes the subgroup builtins without an
// `enable subgroups;`, which it does not parse yet): the exclusive scan of one value per thread
// across the workgroup, in thread order, as scan_common.wgsl's `workgroup_exclusive`, with 3
// barriers instead of 16. Kogge–Stone inside each subgroup by shuffles (log2 S steps, order kept:
// lane l combines the run ending at lane l − d before its own), the subgroup totals in shared
// memory, the first subgroup scans them S at a time, then each thread joins its subgroup's prefix
// to its own lanes'. It needs each subgroup to hold S consecutive threads, lane = lid mod S, which
// WGSL does not promise, and at least two lanes: a workgroup that finds otherwise takes the
// Brent–Kung scan.
var<workgroup> scattered: u32;

fn shuffle_up(q: Dq, d: u32) -> Dq {
    return Dq(subgroupShuffleUp(q.hi, d), subgroupShuffleUp(q.lo, d));
}

// The inclusive scan of `x` over lanes 0 … lane of this subgroup (size = its active lanes).
fn subgroup_inclusive(x: Dq, lane: u32, size: u32) -> Dq {
    var run = x;
    for (var d = 1u; d < size; d <<= 1u) {
        let earlier = shuffle_up(run, d);
        if lane >= d {
            run = combine(earlier, run);
        }
    }
    return run;
}

fn block_exclusive(lid: u32, x: Dq, total: ptr<function, Dq>) -> Dq {
    let size = subgroupAdd(1u);
    let lane = subgroupExclusiveAdd(1u);
    let base = subgroupBroadcastFirst(lid);
    if lid == 0u {
        scattered = 0u;
    }
    workgroupBarrier();
    // Subgroups of one thread would need WG + 1 totals in shared memory, which holds WG.
    if lid != base + lane || base % size != 0u || WG % size != 0u || size < 2u {
        scattered = 1u;
    }
    if workgroupUniformLoad(&scattered) != 0u {
        return workgroup_exclusive(lid, x, total);
    }
    let groups = WG / size;
    let group = lid / size;
    let inclusive = subgroup_inclusive(x, lane, size);
    if lane == size - 1u {
        shared_put(group, inclusive);
    }
    workgroupBarrier();
    // The first subgroup: stage[g] becomes the product of the totals of subgroups 0 … g − 1,
    // stage[groups] the workgroup's total.
    if group == 0u {
        var run = DQ_IDENTITY;
        for (var c = 0u; c < groups; c += size) {
            var v = DQ_IDENTITY;
            if c + lane < groups {
                v = shared_at(c + lane);
            }
            let scanned = subgroup_inclusive(v, lane, size);
            let before = shuffle_up(scanned, 1u);
            if c + lane < groups {
                var prefix = run;
                if lane > 0u {
                    prefix = combine(run, before);
                }
                shared_put(c + lane, prefix);
            }
            let last = Dq(
                subgroupShuffle(scanned.hi, size - 1u),
                subgroupShuffle(scanned.lo, size - 1u),
            );
            run = combine(run, last);
        }
        if lane == 0u {
            shared_put(groups, run);
        }
    }
    workgroupBarrier();
    let before = shuffle_up(inclusive, 1u);
    var prefix = shared_at(group);
    if lane > 0u {
        prefix = combine(prefix, before);
    }
    *total = shared_at(groups);
    workgroupBarrier();
    return prefix;
}
