//! C ABI of the drive controller, for embedding in a drive's firmware or another tool.
//! Declared in `include/contactroll_control.h`. The caller owns the storage (no allocation):
//! at least `cr_drive_controller_size()` bytes, aligned to 8.

use crate::{DriveController, DriveInputs, DriveOutputs, DriveParams};

/// Size in bytes of the controller storage the caller must provide.
#[no_mangle]
pub extern "C" fn cr_drive_controller_size() -> usize {
    core::mem::size_of::<DriveController>()
}

/// Initialise `ctrl` with `params`. Returns 0, or -1 on a null pointer or a sample time ≤ 0.
///
/// # Safety
/// `ctrl` must point to writable storage of `cr_drive_controller_size()` bytes aligned to 8;
/// `params` to a valid `DriveParams`.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_init(
    ctrl: *mut DriveController,
    params: *const DriveParams,
) -> i32 {
    if ctrl.is_null() || params.is_null() {
        return -1;
    }
    let params = *params;
    if params.sample_time.is_nan() || params.sample_time <= 0.0 {
        return -1;
    }
    ctrl.write(DriveController::new(params));
    0
}

/// Start in a steady state at `position` (m) moving with `speed` (m/s) pressing with `force` (N).
///
/// # Safety
/// `ctrl` must have been initialised by `cr_drive_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_reset(
    ctrl: *mut DriveController,
    position: f64,
    speed: f64,
    force: f64,
) -> i32 {
    match ctrl.as_mut() {
        Some(c) => {
            c.reset(position, speed, force);
            0
        }
        None => -1,
    }
}

/// One controller sample. Returns 0, or -1 on a null pointer.
///
/// # Safety
/// `ctrl` initialised by `cr_drive_init`; `input` and `output` valid.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_step(
    ctrl: *mut DriveController,
    input: *const DriveInputs,
    output: *mut DriveOutputs,
) -> i32 {
    match (ctrl.as_mut(), input.as_ref(), output.as_mut()) {
        (Some(c), Some(i), Some(o)) => {
            *o = c.step(i);
            0
        }
        _ => -1,
    }
}

/// Leave the error state.
///
/// # Safety
/// `ctrl` initialised by `cr_drive_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_acknowledge(ctrl: *mut DriveController) -> i32 {
    match ctrl.as_mut() {
        Some(c) => {
            c.acknowledge();
            0
        }
        None => -1,
    }
}
