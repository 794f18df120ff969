//! Every kernel's WGSL through naga, with no adapter needed: the files under shaders/ are the
//! kernel table's and the shared helpers', each module validates, each has one compute entry point.

use std::collections::BTreeSet;
use std::path::Path;

use naga::{AddressSpace, ScalarKind, StorageAccess, TypeInner, VectorSize};
use quatflux::gpu::{Kernel, Layout, Row};

/// The WGSL files that are not kernels: the helpers the kernels are built with.
const SHARED_HELPERS: &[&str] = &[
    "common.wgsl",
    "trig.wgsl",
    "reduce.wgsl",
    "df32.wgsl",
    "scan_common.wgsl",
    "scan_portable.wgsl",
    "scan_subgroup.wgsl",
    "sum_common.wgsl",
];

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
        check_bindings(kernel, &module);
    }
}

/// The kernels whose results docs/gpu.md bounds on any conformant driver: they reach no builtin
/// whose precision WGSL leaves loose (sin, cos, atan2, …: thousands of ulps), and take the
/// builtin sqrt and float division only inside trig.wgsl's `sqrt_c` and `div_c`, which correct
/// them.
const BOUNDED_KERNELS: &[Kernel] = &[
    Kernel::RotateEach,
    Kernel::RotateAll,
    Kernel::ComposeEach,
    Kernel::Chain,
    Kernel::Normalize,
    Kernel::QuatToMatrix,
    Kernel::MatrixToQuat,
    Kernel::QuatToRotvec,
    Kernel::RotvecToQuat,
    Kernel::QuatToAxisAngle,
    Kernel::AxisAngleToQuat,
    Kernel::EulerToQuat,
    Kernel::QuatToEuler,
];

#[test]
fn the_bounded_kernels_use_no_loose_builtin() {
    use naga::{BinaryOperator, Expression, MathFunction as M};
    // Exact or inherited from + − × (WGSL "Floating Point Accuracy"), or integer-only here.
    let exact = |f: M| {
        matches!(
            f,
            M::Abs | M::Min | M::Max | M::Clamp | M::Floor | M::Dot | M::Transpose | M::Determinant
        )
    };
    for &kernel in BOUNDED_KERNELS {
        let source = kernel.module_source();
        let module = naga::front::wgsl::parse_str(&source).unwrap();
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap();
        let functions = module.functions.iter().map(|(h, f)| (f, &info[h])).chain(
            module
                .entry_points
                .iter()
                .enumerate()
                .map(|(i, e)| (&e.function, info.get_entry_point(i))),
        );
        for (function, finfo) in functions {
            let name = function.name.as_deref().unwrap_or("?");
            let corrects = matches!(name, "sqrt_c" | "div_c");
            for (h, expr) in function.expressions.iter() {
                let float = matches!(
                    finfo[h].ty.inner_with(&module.types).scalar_kind(),
                    Some(naga::ScalarKind::Float)
                );
                match *expr {
                    Expression::Math { fun, .. } => assert!(
                        exact(fun) || (corrects && fun == M::Sqrt),
                        "{}: {name} calls {fun:?}",
                        kernel.file()
                    ),
                    Expression::Binary {
                        op: BinaryOperator::Divide | BinaryOperator::Modulo,
                        ..
                    } if float => {
                        assert!(corrects, "{}: {name} divides floats", kernel.file())
                    }
                    _ => {}
                }
            }
        }
    }
}

/// The WGSL element type of an array binding, as the table writes it (`f32`, `u32`, `vec4<f32>`).
fn element_type(module: &naga::Module, ty: naga::Handle<naga::Type>) -> String {
    let scalar = |s: naga::Scalar| match (s.kind, s.width) {
        (ScalarKind::Float, 4) => "f32".to_string(),
        (ScalarKind::Uint, 4) => "u32".to_string(),
        (ScalarKind::Sint, 4) => "i32".to_string(),
        other => format!("{other:?}"),
    };
    let inner = match &module.types[ty].inner {
        TypeInner::Array { base, .. } => &module.types[*base].inner,
        other => return format!("not an array: {other:?}"),
    };
    match inner {
        TypeInner::Scalar(s) => scalar(*s),
        TypeInner::Vector { size, scalar: s } => {
            let n = match size {
                VectorSize::Bi => 2,
                VectorSize::Tri => 3,
                VectorSize::Quad => 4,
            };
            format!("vec{n}<{}>", scalar(*s))
        }
        other => format!("{other:?}"),
    }
}

/// The module declares exactly the bindings of the kernel table: each storage binding's slot,
/// name, element type (from its row type) and access; 0 the uniform params and 4 the writable
/// status; the layout's read-only and writable slots respected.
fn check_bindings(kernel: Kernel, module: &naga::Module) {
    {
        let mut declared: Vec<(u32, String, String, bool)> = Vec::new();
        let mut params = false;
        let mut status = false;
        for (_, var) in module.global_variables.iter() {
            let Some(binding) = &var.binding else {
                continue;
            };
            assert_eq!(binding.group, 0, "{}: group", kernel.file());
            let name = var.name.clone().unwrap_or_default();
            match (binding.binding, var.space) {
                (0, AddressSpace::Uniform) => params = true,
                (4, AddressSpace::Storage { access }) => {
                    assert!(access.contains(StorageAccess::STORE), "{}", kernel.file());
                    status = true;
                }
                (slot, AddressSpace::Storage { access }) => declared.push((
                    slot,
                    name,
                    element_type(module, var.ty),
                    access.contains(StorageAccess::STORE),
                )),
                (slot, space) => panic!("{}: binding {slot} in {space:?}", kernel.file()),
            }
        }
        assert!(params && status, "{}: params and status", kernel.file());
        declared.sort();
        let want: Vec<(u32, String, String, bool)> = kernel
            .bindings()
            .iter()
            .map(|b| {
                (
                    b.slot,
                    b.name.to_string(),
                    b.row.wgsl().to_string(),
                    b.writable,
                )
            })
            .collect();
        assert_eq!(
            declared,
            want,
            "{}: bindings against the table",
            kernel.file()
        );
        for b in kernel.bindings() {
            // The layout's read-only slots must be declared read-only, and the output writable.
            match (kernel.layout(), b.slot) {
                (Layout::Elementwise, 1 | 2) => assert!(!b.writable, "{}", kernel.file()),
                (Layout::Elementwise, 3) => assert!(b.writable, "{}", kernel.file()),
                (Layout::Elementwise, s) => panic!("{}: slot {s} in elementwise", kernel.file()),
                (Layout::Scan, 1 | 6) => assert!(!b.writable, "{}", kernel.file()),
                (Layout::Scan, 2 | 3 | 5) => assert!(b.writable, "{}", kernel.file()),
                (Layout::Scan, s) => panic!("{}: slot {s} in the scan layout", kernel.file()),
            }
            // Elementwise kernels move whole rows: every binding has a row size.
            if kernel.layout() == Layout::Elementwise {
                assert!(
                    !matches!(b.row, Row::Opaque(_)),
                    "{}: {} has no row type",
                    kernel.file(),
                    b.name
                );
            }
            // A packed row (`array<f32>`) is indexed with its own stride, which the element type
            // alone does not show: 3 floats for a vector, 9 for a matrix.
            let own = kernel.source();
            match b.row {
                Row::Vec3 => assert!(
                    own.contains(&format!("{}[3u * i", b.name)),
                    "{}: {} is read as rows of 3 floats",
                    kernel.file(),
                    b.name
                ),
                Row::Mat3 => assert!(
                    own.contains("9u * i") && !own.contains(&format!("{}[3u * i", b.name)),
                    "{}: {} is read as rows of 9 floats",
                    kernel.file(),
                    b.name
                ),
                _ => {}
            }
        }
    }
}

#[test]
fn row_sizes_are_the_rust_types_sizes() {
    use std::mem::size_of;
    assert_eq!(Row::Quat.bytes(1), Some(size_of::<glam::Quat>()));
    assert_eq!(Row::Vec3.bytes(1), Some(size_of::<glam::Vec3>()));
    assert_eq!(Row::Vec4.bytes(1), Some(size_of::<glam::Vec4>()));
    assert_eq!(Row::Mat3.bytes(1), Some(size_of::<glam::Mat3>()));
    assert_eq!(Row::Quats.bytes(5), Some(5 * size_of::<glam::Quat>()));
    assert_eq!(Row::Opaque("f32").bytes(1), None);
}
