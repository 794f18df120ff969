// Workgroup reductions, for the kernels that report a count or a maximum: each workgroup folds
// its threads' values in workgroup memory and one thread adds the result to the status block,
// so a dispatch makes one atomic per workgroup instead of one per row (a hot address serializes
// a real GPU's threads). Call from uniform control flow (every thread of the workgroup, after
// the row loop), with the thread's local index.
var<workgroup> reduce_u32: array<u32, WG>;
var<workgroup> reduce_f32: array<f32, WG>;

fn workgroup_sum(lid: u32, x: u32) -> u32 {
    reduce_u32[lid] = x;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s >> 1u) {
        if lid < s {
            reduce_u32[lid] = reduce_u32[lid] + reduce_u32[lid + s];
        }
        workgroupBarrier();
    }
    return reduce_u32[0];
}

// The largest of non-negative, finite x.
fn workgroup_max(lid: u32, x: f32) -> f32 {
    reduce_f32[lid] = x;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s >> 1u) {
        if lid < s {
            reduce_f32[lid] = max(reduce_f32[lid], reduce_f32[lid + s]);
        }
        workgroupBarrier();
    }
    return reduce_f32[0];
}

// Grid-stride rounds for n rows: the same for every thread, so the row loop `for round <
// rounds` (rows past n skipped inside) keeps the reduction after it in uniform control flow.
fn grid_rounds(n: u32, stride: u32) -> u32 {
    return n / stride + select(0u, 1u, n % stride != 0u);
}
