// The prefix-product passes' block step where the device has no subgroup operations (appended
// after scan_common.wgsl; scan_subgroup.wgsl replaces it where it has them): the exclusive scan of
// the threads' totals is scan_common.wgsl's Brent–Kung.
fn block_exclusive(lid: u32, x: Dq, total: ptr<function, Dq>) -> Dq {
    return workgroup_exclusive(lid, x, total);
}
