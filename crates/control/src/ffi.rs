//! C ABI of the drive controller, for embedding in a drive's firmware or another tool.
//! Declared in `include/contactroll_control.h`. The caller owns the storage (no allocation):
//! at least `cr_drive_controller_size()` bytes, aligned to 8. No function panics.
//!
//! Versioning: `CrDriveParams` starts with `struct_size` (bytes, filled by the caller, e.g. by
//! `cr_drive_params_default`). New parameters are only ever appended, each at a multiple of 8
//! bytes, so a binary built against an older header passes a prefix of today's struct: the
//! library accepts every size that ends on a field (rounded up to the struct's alignment),
//! fills the missing tail with the ideal values of `DriveParams::ideal`, and refuses any other
//! size (too small to hold `sample_time`, cut inside a field, or larger than it knows) with
//! `CR_ERR_STRUCT_SIZE`.

use core::mem::{align_of, offset_of, size_of};

use crate::{DriveController, DriveInputs, DriveOutputs, DriveParams};

/// Success.
pub const CR_OK: i32 = 0;
/// A null pointer.
pub const CR_ERR_NULL: i32 = -1;
/// `struct_size` of `CrDriveParams` is not the size of any version of the struct.
pub const CR_ERR_STRUCT_SIZE: i32 = -2;
/// A NaN or infinite argument of `cr_drive_reset` (the drive is then in its error state).
pub const CR_ERR_NON_FINITE_ARGUMENT: i32 = -3;
// Parameter out of range: `ParamError::code()`, -10 … -22.

/// The parameters as the C ABI passes them: a size header, then the fields of `DriveParams`
/// (flat in the header: the nested struct has the same layout).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrDriveParams {
    /// sizeof(CrDriveParams) of the caller's header (bytes).
    pub struct_size: u32,
    /// 0; keeps the doubles 8-aligned on every target.
    pub reserved: u32,
    pub params: DriveParams,
}

impl CrDriveParams {
    /// The current struct with `params`.
    pub const fn new(params: DriveParams) -> Self {
        CrDriveParams {
            struct_size: size_of::<CrDriveParams>() as u32,
            reserved: 0,
            params,
        }
    }
}

/// End (bytes from the start of `CrDriveParams`) of each parameter, in order. A struct of an
/// older header ends after one of them; `sample_time` has no default and must be present.
macro_rules! field_end {
    ($field:ident, $t:ty) => {
        offset_of!(CrDriveParams, params) + offset_of!(DriveParams, $field) + size_of::<$t>()
    };
}

/// sizeof of every version of `CrDriveParams`: each field end rounded up to the struct's
/// alignment (the trailing padding a C compiler adds). Computed at compile time.
// Const evaluation: an overflow or a bad index fails the build.
#[allow(clippy::arithmetic_side_effects, clippy::indexing_slicing)]
const KNOWN_PARAM_SIZES: [usize; 13] = {
    let mut sizes = [
        field_end!(sample_time, f64),
        field_end!(encoder_resolution, f64),
        field_end!(speed_filter_time_constant, f64),
        field_end!(suppression_time_constant, f64),
        field_end!(integral_time, f64),
        field_end!(force_ramp, f64),
        field_end!(peak_force, f64),
        field_end!(continuous_force, f64),
        field_end!(thermal_time_constant, f64),
        field_end!(standstill_derating, f64),
        field_end!(standstill_speed, f64),
        field_end!(velocity_limit, f64),
        field_end!(computation_delay, u8),
    ];
    let align = align_of::<CrDriveParams>();
    let mut i = 0;
    while i < sizes.len() {
        sizes[i] = sizes[i].div_ceil(align) * align;
        i += 1;
    }
    sizes
};

/// Is `size` the sizeof of a version of `CrDriveParams` (a prefix ending on a field)?
fn known_params_size(size: usize) -> bool {
    KNOWN_PARAM_SIZES.contains(&size)
}

/// The parameters of a caller's struct of any known version, the missing tail ideal.
///
/// # Safety
/// `src` null or pointing to at least `src->struct_size` readable bytes.
unsafe fn read_params(src: *const CrDriveParams) -> Result<DriveParams, i32> {
    if src.is_null() {
        return Err(CR_ERR_NULL);
    }
    let size = (src as *const u32).read() as usize;
    if !known_params_size(size) {
        return Err(CR_ERR_STRUCT_SIZE);
    }
    let mut full = CrDriveParams::new(DriveParams::ideal(0.0));
    // Plain old data (f64, u8): every byte pattern is a valid value.
    core::ptr::copy_nonoverlapping(
        src as *const u8,
        &mut full as *mut CrDriveParams as *mut u8,
        size,
    );
    Ok(full.params)
}

/// Size in bytes of the controller storage the caller must provide.
#[no_mangle]
pub extern "C" fn cr_drive_controller_size() -> usize {
    size_of::<DriveController>()
}

/// sizeof(CrDriveParams) of this library's version.
#[no_mangle]
pub extern "C" fn cr_drive_params_size() -> usize {
    size_of::<CrDriveParams>()
}

/// sizeof(CrDriveInputs).
#[no_mangle]
pub extern "C" fn cr_drive_inputs_size() -> usize {
    size_of::<DriveInputs>()
}

/// sizeof(CrDriveOutputs).
#[no_mangle]
pub extern "C" fn cr_drive_outputs_size() -> usize {
    size_of::<DriveOutputs>()
}

/// Fill the first `struct_size` bytes of `params` with the ideal parameters for
/// `sample_time` and set `params->struct_size`. Returns `CR_OK`, `CR_ERR_NULL` or
/// `CR_ERR_STRUCT_SIZE`. The header's `cr_drive_params_default` passes `sizeof *params`.
///
/// # Safety
/// `params` null or pointing to `struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_params_fill(
    params: *mut CrDriveParams,
    struct_size: usize,
    sample_time: f64,
) -> i32 {
    if params.is_null() {
        return CR_ERR_NULL;
    }
    if !known_params_size(struct_size) {
        return CR_ERR_STRUCT_SIZE;
    }
    let mut full = CrDriveParams::new(DriveParams::ideal(sample_time));
    full.struct_size = struct_size as u32;
    core::ptr::copy_nonoverlapping(
        &full as *const CrDriveParams as *const u8,
        params as *mut u8,
        struct_size,
    );
    CR_OK
}

/// Initialise `ctrl` with `params`. Returns `CR_OK`, `CR_ERR_NULL`, `CR_ERR_STRUCT_SIZE`, or
/// the `ParamError` code (-10 … -22) of the first parameter outside its range; on an error
/// `ctrl` is left untouched.
///
/// # Safety
/// `ctrl` must point to writable storage of `cr_drive_controller_size()` bytes aligned to 8;
/// `params` to a `CrDriveParams` of `params->struct_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_init(
    ctrl: *mut DriveController,
    params: *const CrDriveParams,
) -> i32 {
    if ctrl.is_null() {
        return CR_ERR_NULL;
    }
    let controller =
        read_params(params).and_then(|p| DriveController::new(p).map_err(|e| e.code()));
    match controller {
        Ok(c) => {
            ctrl.write(c);
            CR_OK
        }
        Err(code) => code,
    }
}

/// Replace the parameters of a running controller, keeping its state. Same codes as
/// `cr_drive_init`; on an error the old parameters stay in force.
///
/// # Safety
/// `ctrl` initialised by `cr_drive_init`; `params` as for `cr_drive_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_set_params(
    ctrl: *mut DriveController,
    params: *const CrDriveParams,
) -> i32 {
    let Some(c) = ctrl.as_mut() else {
        return CR_ERR_NULL;
    };
    match read_params(params).and_then(|p| c.set_params(p).map_err(|e| e.code())) {
        Ok(()) => CR_OK,
        Err(code) => code,
    }
}

/// Start in a steady state at `position` (m) moving with `speed` (m/s) pressing with `force`
/// (N, held within the peak force). Returns `CR_OK`, `CR_ERR_NULL`, or
/// `CR_ERR_NON_FINITE_ARGUMENT` (the drive is then in its error state).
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
            if position.is_finite() && speed.is_finite() && force.is_finite() {
                CR_OK
            } else {
                CR_ERR_NON_FINITE_ARGUMENT
            }
        }
        None => CR_ERR_NULL,
    }
}

/// One controller sample. Returns `CR_OK`, or `CR_ERR_NULL`.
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
            CR_OK
        }
        _ => CR_ERR_NULL,
    }
}

/// Leave the error state; the force then ramps up from 0. Returns `CR_OK`, or `CR_ERR_NULL`.
///
/// # Safety
/// `ctrl` initialised by `cr_drive_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_acknowledge(ctrl: *mut DriveController) -> i32 {
    match ctrl.as_mut() {
        Some(c) => {
            c.acknowledge();
            CR_OK
        }
        None => CR_ERR_NULL,
    }
}

/// Why the drive is in its error state: an `ErrorReason` code (`CR_REASON_*`, 0 = none), or
/// `CR_ERR_NULL`.
///
/// # Safety
/// `ctrl` initialised by `cr_drive_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_drive_error_code(ctrl: *const DriveController) -> i32 {
    match ctrl.as_ref() {
        Some(c) => c.error_reason() as i32,
        None => CR_ERR_NULL,
    }
}
