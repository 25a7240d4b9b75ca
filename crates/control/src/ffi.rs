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

use crate::{
    DriveCommand, DriveController, DriveInputs, DriveOutputs, DriveParams, DriveStateMachine,
    StateMachineInputs, StateMachineOutputs, StateMachineParams,
};

/// Success.
pub const CR_OK: i32 = 0;
/// A null pointer.
pub const CR_ERR_NULL: i32 = -1;
/// `struct_size` of `CrDriveParams` is not the size of any version of the struct.
pub const CR_ERR_STRUCT_SIZE: i32 = -2;
/// A NaN or infinite argument of `cr_drive_reset` (the drive is then in its error state).
pub const CR_ERR_NON_FINITE_ARGUMENT: i32 = -3;
/// `cr_state_machine_command`: the state does not accept the command (nothing changed).
pub const CR_ERR_COMMAND_REFUSED: i32 = -4;
/// `cr_state_machine_command`: no such command code.
pub const CR_ERR_UNKNOWN_COMMAND: i32 = -5;
// Parameter out of range: `ParamError::code()`, -10 … -22; `StateMachineParamError::code()`,
// -23 … -45.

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

/// A caller's versioned struct (starting with `u32 struct_size`) of any size in `known`,
/// the missing tail taken from `full`.
///
/// # Safety
/// `src` null or pointing to at least `src->struct_size` readable bytes; `T` plain old data
/// (f64, u32, u8: every byte pattern is a valid value).
unsafe fn read_versioned<T: Copy>(src: *const T, known: &[usize], mut full: T) -> Result<T, i32> {
    if src.is_null() {
        return Err(CR_ERR_NULL);
    }
    let size = (src as *const u32).read() as usize;
    if !known.contains(&size) || size > size_of::<T>() {
        return Err(CR_ERR_STRUCT_SIZE);
    }
    core::ptr::copy_nonoverlapping(src as *const u8, &mut full as *mut T as *mut u8, size);
    Ok(full)
}

/// The parameters of a caller's struct of any known version, the missing tail ideal.
///
/// # Safety
/// `src` null or pointing to at least `src->struct_size` readable bytes.
unsafe fn read_params(src: *const CrDriveParams) -> Result<DriveParams, i32> {
    let full = CrDriveParams::new(DriveParams::ideal(0.0));
    read_versioned(src, &KNOWN_PARAM_SIZES, full).map(|p| p.params)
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

// -- the drive's state machine -----------------------------------------------------------

/// The state machine's parameters as the C ABI passes them, versioned like `CrDriveParams`
/// (a size header; parameters only appended, each a double; a missing tail takes
/// `StateMachineParams::defaults()`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrStateMachineParams {
    /// sizeof(CrStateMachineParams) of the caller's header (bytes).
    pub struct_size: u32,
    /// 0; keeps the doubles 8-aligned on every target.
    pub reserved: u32,
    pub params: StateMachineParams,
}

impl CrStateMachineParams {
    /// The current struct with `params`.
    pub const fn new(params: StateMachineParams) -> Self {
        CrStateMachineParams {
            struct_size: size_of::<CrStateMachineParams>() as u32,
            reserved: 0,
            params,
        }
    }
}

/// sizeof of every version of `CrStateMachineParams`: today's only (every field a double:
/// a later version appends, and its sizes join this list).
const KNOWN_STATE_MACHINE_PARAM_SIZES: [usize; 1] = [size_of::<CrStateMachineParams>()];

/// sizeof(DriveStateMachine): the storage the caller provides, 8-aligned.
#[no_mangle]
pub extern "C" fn cr_state_machine_size() -> usize {
    size_of::<DriveStateMachine>()
}

/// sizeof(CrStateMachineParams) of this library's version.
#[no_mangle]
pub extern "C" fn cr_state_machine_params_size() -> usize {
    size_of::<CrStateMachineParams>()
}

/// sizeof(CrStateMachineInputs).
#[no_mangle]
pub extern "C" fn cr_state_machine_inputs_size() -> usize {
    size_of::<StateMachineInputs>()
}

/// sizeof(CrStateMachineOutputs).
#[no_mangle]
pub extern "C" fn cr_state_machine_outputs_size() -> usize {
    size_of::<StateMachineOutputs>()
}

/// Fill `params` (of `struct_size` bytes) with `StateMachineParams::defaults()` and set
/// `params->struct_size`. `CR_OK`, `CR_ERR_NULL` or `CR_ERR_STRUCT_SIZE`.
///
/// # Safety
/// `params` null or pointing to `struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_params_fill(
    params: *mut CrStateMachineParams,
    struct_size: usize,
) -> i32 {
    if params.is_null() {
        return CR_ERR_NULL;
    }
    if !KNOWN_STATE_MACHINE_PARAM_SIZES.contains(&struct_size) {
        return CR_ERR_STRUCT_SIZE;
    }
    let mut full = CrStateMachineParams::new(StateMachineParams::defaults());
    full.struct_size = struct_size as u32;
    core::ptr::copy_nonoverlapping(
        &full as *const CrStateMachineParams as *const u8,
        params as *mut u8,
        struct_size,
    );
    CR_OK
}

/// Both parameter sets of a caller, or the ABI error code.
///
/// # Safety
/// As `read_versioned` for each pointer.
unsafe fn read_both(
    drive: *const CrDriveParams,
    params: *const CrStateMachineParams,
) -> Result<(DriveParams, StateMachineParams), i32> {
    let d = read_params(drive)?;
    let full = CrStateMachineParams::new(StateMachineParams::defaults());
    let p = read_versioned(params, &KNOWN_STATE_MACHINE_PARAM_SIZES, full)?.params;
    Ok((d, p))
}

/// Initialise `sm` in Disabled. `CR_OK`, `CR_ERR_NULL`, `CR_ERR_STRUCT_SIZE`, or the code of
/// the first parameter outside its range (drive −10 … −22, then state machine −23 … −45);
/// on an error `sm` is left untouched.
///
/// # Safety
/// `sm` writable storage of `cr_state_machine_size()` bytes aligned to 8; `drive` and
/// `params` versioned structs of their `struct_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_init(
    sm: *mut DriveStateMachine,
    drive: *const CrDriveParams,
    params: *const CrStateMachineParams,
) -> i32 {
    if sm.is_null() {
        return CR_ERR_NULL;
    }
    let machine = read_both(drive, params)
        .and_then(|(d, p)| DriveStateMachine::new(d, p).map_err(|e| e.code()));
    match machine {
        Ok(m) => {
            sm.write(m);
            CR_OK
        }
        Err(code) => code,
    }
}

/// Replace both parameter sets at run time, keeping the state. Codes as
/// `cr_state_machine_init`; on an error the old parameters stay.
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`; the structs as there.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_set_params(
    sm: *mut DriveStateMachine,
    drive: *const CrDriveParams,
    params: *const CrStateMachineParams,
) -> i32 {
    let Some(m) = sm.as_mut() else {
        return CR_ERR_NULL;
    };
    match read_both(drive, params).and_then(|(d, p)| m.set_params(d, p).map_err(|e| e.code())) {
        Ok(()) => CR_OK,
        Err(code) => code,
    }
}

/// The set-point ramps at run time (SetRampUp / SetRampDown): force rise and fall (N/s),
/// damping rise and fall ((N·s/m)/s), each in (0, inf]. `CR_OK`, `CR_ERR_NULL`, or the
/// code of the first rate outside its range (−23 … −26; the old rates stay).
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_set_ramps(
    sm: *mut DriveStateMachine,
    force_up: f64,
    force_down: f64,
    damping_up: f64,
    damping_down: f64,
) -> i32 {
    match sm.as_mut() {
        Some(m) => match m.set_ramps(force_up, force_down, damping_up, damping_down) {
            Ok(()) => CR_OK,
            Err(e) => e.code(),
        },
        None => CR_ERR_NULL,
    }
}

/// Start pressing in a steady state at `position` (m), `speed` (m/s), `force` (N) and
/// `damping_constant` (N·s/m). `CR_OK`, `CR_ERR_NULL`, or `CR_ERR_NON_FINITE_ARGUMENT` (the
/// machine is then in its Controller fault).
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_start_pressing(
    sm: *mut DriveStateMachine,
    position: f64,
    speed: f64,
    force: f64,
    damping_constant: f64,
) -> i32 {
    match sm.as_mut() {
        Some(m) => {
            m.start_pressing(position, speed, force, damping_constant);
            let finite = [position, speed, force, damping_constant]
                .iter()
                .all(|v| v.is_finite());
            if finite {
                CR_OK
            } else {
                CR_ERR_NON_FINITE_ARGUMENT
            }
        }
        None => CR_ERR_NULL,
    }
}

/// A command (`CR_CMD_*`), acting from the next sample. `CR_OK`, `CR_ERR_NULL`,
/// `CR_ERR_UNKNOWN_COMMAND`, or `CR_ERR_COMMAND_REFUSED` (the state does not take it).
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_command(sm: *mut DriveStateMachine, command: i32) -> i32 {
    let Some(m) = sm.as_mut() else {
        return CR_ERR_NULL;
    };
    let Some(c) = u8::try_from(command).ok().and_then(DriveCommand::from_code) else {
        return CR_ERR_UNKNOWN_COMMAND;
    };
    match m.command(c) {
        Ok(()) => CR_OK,
        Err(_) => CR_ERR_COMMAND_REFUSED,
    }
}

/// One sample. `CR_OK` or `CR_ERR_NULL`.
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`; `input` and `output` valid.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_step(
    sm: *mut DriveStateMachine,
    input: *const StateMachineInputs,
    output: *mut StateMachineOutputs,
) -> i32 {
    match (sm.as_mut(), input.as_ref(), output.as_mut()) {
        (Some(m), Some(i), Some(o)) => {
            *o = m.step(i);
            CR_OK
        }
        _ => CR_ERR_NULL,
    }
}

/// The state (`CR_STATE_*`), or `CR_ERR_NULL`.
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_state(sm: *const DriveStateMachine) -> i32 {
    match sm.as_ref() {
        Some(m) => m.state() as i32,
        None => CR_ERR_NULL,
    }
}

/// The latched fault (`CR_FAULT_*`, 0 = none), or `CR_ERR_NULL`.
///
/// # Safety
/// `sm` initialised by `cr_state_machine_init`.
#[no_mangle]
pub unsafe extern "C" fn cr_state_machine_fault(sm: *const DriveStateMachine) -> i32 {
    match sm.as_ref() {
        Some(m) => m.fault() as i32,
        None => CR_ERR_NULL,
    }
}
