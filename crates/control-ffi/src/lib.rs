//! Links the `no_std` controller's C ABI (`cr_drive_*`, declared in
//! `crates/control/include/contactroll_control.h`) into a static and a shared library for a
//! host C toolchain. A drive's firmware links the `no_std` crate with its own panic handler.
pub use contactroll_control::ffi::*;
