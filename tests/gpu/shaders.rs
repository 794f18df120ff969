//! Every kernel's WGSL through naga, with no adapter needed: the files under shaders/ are the
//! kernel table's and the shared helpers', each module validates, each has one compute entry point.

use std::collections::BTreeSet;
use std::path::Path;

use quatflux::gpu::Kernel;

/// The WGSL files that are not kernels: the helpers the kernels are built with.
const SHARED_HELPERS: &[&str] = &["common.wgsl", "scan_common.wgsl", "sum_common.wgsl"];

#[test]
fn the_shader_folder_holds_the_kernel_table_and_the_shared_helpers() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let on_disk: BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".wgsl"))
        .collect();
    let files: Vec<&str> = Kernel::ALL.iter().map(|k| k.file()).collect();
    let in_table: BTreeSet<String> = files
        .iter()
        .chain(SHARED_HELPERS)
        .map(|s| s.to_string())
        .collect();
    assert_eq!(
        in_table.len(),
        files.len() + SHARED_HELPERS.len(),
        "a kernel's file is also a shared helper's, or two kernels share a file: {files:?}"
    );
    let unlisted: Vec<_> = on_disk.difference(&in_table).collect();
    let missing: Vec<_> = in_table.difference(&on_disk).collect();
    assert!(
        unlisted.is_empty() && missing.is_empty(),
        "shaders/ and the kernel table differ: files no kernel names {unlisted:?}, \
         names with no file {missing:?}"
    );
}

#[test]
fn every_kernel_is_valid_wgsl_for_naga_with_one_compute_entry_point() {
    // Parse and validate every module as wgpu will see it (the shared helpers, then the kernel).
    for &kernel in Kernel::ALL {
        let file = kernel.file();
        let source = kernel.module_source();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{file}: {}", e.emit_to_string(&source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{file}: {e:?}"));
        // The pipelines are built with entry point `main`: exactly one, a compute stage with a
        // workgroup size within wgpu's default limits (256 invocations, 256 × 256 × 64).
        let names: Vec<&str> = module
            .entry_points
            .iter()
            .map(|e| e.name.as_str())
            .collect();
        assert_eq!(names, ["main"], "{file}: entry points");
        let entry = &module.entry_points[0];
        assert_eq!(entry.stage, naga::ShaderStage::Compute, "{file}: stage");
        let [x, y, z] = entry.workgroup_size;
        assert!(
            x >= 1 && y >= 1 && z >= 1 && x <= 256 && y <= 256 && z <= 64 && x * y * z <= 256,
            "{file}: workgroup size {:?}",
            entry.workgroup_size
        );
        // Bindings against the kernel table (group, binding, storage access, uniform) come here:
        // check_bindings(kernel, &module);
    }
}
