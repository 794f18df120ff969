//! The operation table against the WGSL, through naga (no adapter needed): every kernel's module
//! declares exactly the bindings the table lists, with the element type its rows imply and the
//! access the layout gives, and the shared 0 (params, uniform) and 4 (status) where it uses them.

use naga::{AddressSpace, ScalarKind, StorageAccess, TypeInner, VectorSize};
use quatflux::gpu::{Kernel, Layout, Row};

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

#[test]
fn every_kernel_declares_the_bindings_of_the_table() {
    for &kernel in Kernel::ALL {
        let source = kernel.module_source();
        let module = naga::front::wgsl::parse_str(&source)
            .unwrap_or_else(|e| panic!("{}: {}", kernel.file(), e.emit_to_string(&source)));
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
                    element_type(&module, var.ty),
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
                (Layout::Scan, 1) => assert!(!b.writable, "{}", kernel.file()),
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
