//! The FMI 3.0 Co-Simulation functions (after the standard's `fmi3Functions.h`) over the same
//! instances as FMI 2.0: Float64, Int32 and Boolean variables, whole-sample steps, no event
//! mode, no clocks (the controller's sample time is its fixed communication step). Every
//! function of the standard is exported, since importers bind them all; those of other
//! interfaces or types refuse with `fmi3Error`.

use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::{log_to, read_resources, LogSink, Logger3, ERROR, OK};
use crate::variables::Type;
use crate::{get_values, message_of, set_values, text, with_instance, Instance, Mode};

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    with_instance(instance, |i| {
        i.set_debug_logging(logging_on);
        OK
    })
}

/// # Safety
/// FMI 3.0: the arguments as `fmi3InstantiateCoSimulation` specifies them; `resource_path`
/// the absolute path of `resources/` (with its trailing separator).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required_intermediate: usize,
    environment: *mut c_void,
    log_message: Option<Logger3>,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    let sink = log_message.map_or(LogSink::None, |l| LogSink::Fmi3(l, environment));
    let name = text(instance_name);
    let made = catch_unwind(AssertUnwindSafe(|| {
        if event_mode_used {
            return Err("eventModeUsed: this FMU has no event mode (hasEventMode = false)".into());
        }
        let dir = std::path::PathBuf::from(text(resource_path));
        let resources = read_resources(&dir)?;
        Instance::new(
            &name,
            &text(instantiation_token),
            resources,
            sink,
            logging_on,
        )
    }));
    let failed = match made {
        Ok(Ok(inst)) => return Box::into_raw(Box::new(inst)) as *mut c_void,
        Ok(Err(e)) => e,
        Err(panic) => format!(
            "internal error (a bug of contactroll): {}",
            message_of(&*panic)
        ),
    };
    let cname = CString::new(name.replace('\0', "")).unwrap_or_default();
    log_to(
        sink,
        &cname,
        ERROR,
        "logStatusError",
        &format!("fmi3InstantiateCoSimulation: {failed}"),
    );
    std::ptr::null_mut()
}

/// Co-Simulation only.
#[no_mangle]
pub extern "C" fn fmi3InstantiateModelExchange() -> *mut c_void {
    std::ptr::null_mut()
}

/// Co-Simulation only.
#[no_mangle]
pub extern "C" fn fmi3InstantiateScheduledExecution() -> *mut c_void {
    std::ptr::null_mut()
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    crate::fmi2FreeInstance(instance)
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> c_int {
    with_instance(instance, |i| {
        match i.setup_experiment(start_time, stop_time_defined.then_some(stop_time)) {
            OK => i.enter_initialization(),
            failed => failed,
        }
    })
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> c_int {
    with_instance(instance, |i| i.exit_initialization())
}

/// Step mode follows initialisation directly (no event mode).
///
/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: *mut c_void) -> c_int {
    with_instance(instance, |i| {
        if i.mode == Mode::Step {
            OK
        } else {
            i.fail("fmi3EnterStepMode: initialisation has not ended")
        }
    })
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> c_int {
    with_instance(instance, |i| i.terminate())
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> c_int {
    with_instance(instance, |i| i.reset())
}

/// # Safety
/// FMI 3.0: `vr` of `n` and `values` of `n_values` elements (scalars only: n = n_values).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    get_values(instance, vr, n.min(n_values), values, Type::Real, |v| v)
}

/// # Safety
/// As `fmi3GetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    set_values(instance, vr, n.min(n_values), values, Type::Real, |v| v)
}

/// # Safety
/// As `fmi3GetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut i32,
    n_values: usize,
) -> c_int {
    get_values(instance, vr, n.min(n_values), values, Type::Integer, |v| {
        v as i32
    })
}

/// # Safety
/// As `fmi3GetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt32(
    instance: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const i32,
    n_values: usize,
) -> c_int {
    set_values(
        instance,
        vr,
        n.min(n_values),
        values,
        Type::Integer,
        f64::from,
    )
}

/// # Safety
/// As `fmi3GetFloat64` (`fmi3Boolean` is C's `bool`).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *mut bool,
    n_values: usize,
) -> c_int {
    get_values(instance, vr, n.min(n_values), values, Type::Boolean, |v| {
        v != 0.0
    })
}

/// # Safety
/// As `fmi3GetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    instance: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const bool,
    n_values: usize,
) -> c_int {
    set_values(instance, vr, n.min(n_values), values, Type::Boolean, |v| {
        f64::from(u8::from(v))
    })
}

/// # Safety
/// `state` a valid pointer to an `fmi3FMUState` (null or one this FMU made).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: *mut c_void, state: *mut *mut c_void) -> c_int {
    crate::fmi2GetFMUstate(instance, state)
}

/// # Safety
/// `state` made by `fmi3GetFMUState` of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: *mut c_void, state: *mut c_void) -> c_int {
    crate::fmi2SetFMUstate(instance, state)
}

/// # Safety
/// `state` a valid pointer to an `fmi3FMUState` made by `fmi3GetFMUState`, or to null.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: *mut c_void, state: *mut *mut c_void) -> c_int {
    crate::fmi2FreeFMUstate(instance, state)
}

/// # Safety
/// `instance` from `fmi3InstantiateCoSimulation`; the out pointers valid or null.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    current: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    with_instance(instance, |i| {
        let status = i.do_step(current, h);
        for flag in [event_handling_needed, terminate_simulation, early_return] {
            if let Some(f) = flag.as_mut() {
                *f = false;
            }
        }
        if let Some(t) = last_successful_time.as_mut() {
            *t = i.time();
        }
        status
    })
}

/// The FMI 3.0 functions of other interfaces and types: refused. Declared with the instance
/// only (the remaining arguments are the caller's to pass and clean up in the C calling
/// conventions of the supported platforms; none is read).
macro_rules! refused {
    ($($name:ident),* $(,)?) => {$(
        /// Not provided by this FMU: `fmi3Error` with a logged message.
        ///
        /// # Safety
        /// `instance` null or from `fmi3InstantiateCoSimulation`.
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: *mut c_void) -> c_int {
            with_instance(instance, |i| {
                i.fail(concat!(stringify!($name), ": not provided by this FMU (Float64, Int32 and Boolean variables; Co-Simulation without event mode or clocks)"))
            })
        }
    )*};
}

refused!(
    fmi3EnterEventMode,
    fmi3GetFloat32,
    fmi3SetFloat32,
    fmi3GetInt8,
    fmi3SetInt8,
    fmi3GetUInt8,
    fmi3SetUInt8,
    fmi3GetInt16,
    fmi3SetInt16,
    fmi3GetUInt16,
    fmi3SetUInt16,
    fmi3GetUInt32,
    fmi3SetUInt32,
    fmi3GetInt64,
    fmi3SetInt64,
    fmi3GetUInt64,
    fmi3SetUInt64,
    fmi3GetString,
    fmi3SetString,
    fmi3GetBinary,
    fmi3SetBinary,
    fmi3GetClock,
    fmi3SetClock,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3EvaluateDiscreteStates,
    fmi3UpdateDiscreteStates,
    fmi3EnterContinuousTimeMode,
    fmi3CompletedIntegratorStep,
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetEventIndicators,
    fmi3GetContinuousStates,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfContinuousStates,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition,
);
