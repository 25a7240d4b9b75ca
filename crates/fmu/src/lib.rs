//! FMI 2.0 (and 3.0, `fmi3.rs`) Co-Simulation FMUs of contactroll, built from the same Rust code the simulation
//! runs (nothing re-implemented): `controller` (one drive's controller, stepping at its sample
//! time), `plant` (the lumped winder with the drives' force command and an external force as
//! inputs) and `winder` (plant and controllers, the scenario's schedule acting inside).
//!
//! One shared library serves the three: `resources/fmu.json` (written by
//! `contactroll export-fmu`) names the kind, the scenario's core config and the parameter
//! records. The FMI functions are declared here in Rust after the FMI 2.0 standard's
//! `fmi2Functions.h`; every one catches a panic (logged, `fmi2Error`), so none crosses the C
//! ABI. Communication steps are whole numbers of controller samples (the controller FMU: one).
//! The same instances answer the FMI 3.0 Co-Simulation functions (`fmi3.rs`).
//! `fmi2GetFMUstate`/`fmi2SetFMUstate` copy the model; serialising it is not supported.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

mod fmi3;
pub mod instance;
mod models;
pub mod variables;

pub use instance::{
    describe, read_resources, uri_path, CallbackFunctions, Instance, LogSink, Mode,
};
use instance::{log_to, Saved, ERROR, OK, WARNING};
use variables::{Kind, Type};

/// fmi2Status codes with no constant above.
const DISCARD: c_int = 2;

pub(crate) fn message_of(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Run `f` on the instance behind `c`; a null instance is `fmi2Error`, a panic is logged and
/// leaves the instance in its error state.
///
/// # Safety
/// `c` null or an instance from `fmi2Instantiate` not yet freed.
pub(crate) unsafe fn with_instance(
    c: *mut c_void,
    f: impl FnOnce(&mut Instance) -> c_int,
) -> c_int {
    let Some(inst) = (c as *mut Instance).as_mut() else {
        return ERROR;
    };
    let ptr = inst as *mut Instance;
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ptr))) {
        Ok(status) => status,
        Err(panic) => {
            let inst = &mut *ptr;
            inst.mode = Mode::Error;
            inst.fail(&format!(
                "internal error (a bug of contactroll): {}",
                message_of(&*panic)
            ))
        }
    }
}

/// The `n` entries of a C array (none for a null pointer or n = 0).
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    if p.is_null() || n == 0 {
        &[]
    } else {
        std::slice::from_raw_parts(p, n)
    }
}

pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> &'a mut [T] {
    if p.is_null() || n == 0 {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, n)
    }
}

pub(crate) unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        CStr::from_ptr(p).to_string_lossy().into_owned()
    }
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// FMI 2.0: the arguments as `fmi2Instantiate` specifies them.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let callbacks = functions.as_ref();
    let name = text(instance_name);
    let made = catch_unwind(AssertUnwindSafe(|| {
        if fmu_type != 1 {
            return Err("fmuType: this FMU is for Co-Simulation only".to_string());
        }
        let location = text(resource_location);
        let dir = uri_path(&location)
            .ok_or_else(|| format!("fmuResourceLocation '{location}' is not a file: URI"))?;
        let resources = read_resources(&dir)?;
        Instance::new(
            &name,
            &text(guid),
            resources,
            LogSink::of_fmi2(callbacks),
            logging_on != 0,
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
        LogSink::of_fmi2(callbacks),
        &cname,
        ERROR,
        "logStatusError",
        &format!("fmi2Instantiate: {failed}"),
    );
    std::ptr::null_mut()
}

/// # Safety
/// `c` from `fmi2Instantiate`, not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Instance))));
    }
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    with_instance(c, |i| {
        i.set_debug_logging(logging_on != 0);
        OK
    })
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> c_int {
    with_instance(c, |i| {
        i.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
    })
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    with_instance(c, |i| i.enter_initialization())
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    with_instance(c, |i| i.exit_initialization())
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    with_instance(c, |i| i.terminate())
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
    with_instance(c, |i| i.reset())
}

/// Get `n` values of type `t` into `out` through `convert`.
pub(crate) unsafe fn get_values<T>(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    out: *mut T,
    t: Type,
    convert: impl Fn(f64) -> T,
) -> c_int {
    with_instance(c, |i| {
        let out = slice_mut(out, n);
        for (slot, &r) in out.iter_mut().zip(slice(vr, n)) {
            match i.get(r, t) {
                Ok(v) => *slot = convert(v),
                Err(e) => return i.fail(&e),
            }
        }
        OK
    })
}

/// Set `n` values of type `t` from `values`.
pub(crate) unsafe fn set_values<T: Copy>(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    values: *const T,
    t: Type,
    convert: impl Fn(T) -> f64,
) -> c_int {
    with_instance(c, |i| {
        let mut status = OK;
        for (&r, &v) in slice(vr, n).iter().zip(slice(values, n)) {
            match i.set(r, convert(v), t) {
                Ok(None) => {}
                Ok(Some(warning)) => {
                    // A refused command: logged, fmi2Warning, the FMU goes on.
                    i.log(WARNING, &warning);
                    status = WARNING;
                }
                Err(e) => return i.fail(&e),
            }
        }
        status
    })
}

/// # Safety
/// FMI 2.0: `vr` and `value` arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut f64,
) -> c_int {
    get_values(c, vr, n, value, Type::Real, |v| v)
}

/// # Safety
/// FMI 2.0: `vr` and `value` arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut c_int,
) -> c_int {
    get_values(c, vr, n, value, Type::Integer, |v| v as c_int)
}

/// # Safety
/// FMI 2.0: `vr` and `value` arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut c_int,
) -> c_int {
    get_values(c, vr, n, value, Type::Boolean, |v| (v != 0.0) as c_int)
}

/// No String variables.
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *mut *const c_char,
) -> c_int {
    with_instance(c, |i| {
        if n == 0 {
            OK
        } else {
            i.fail("fmi2GetString: this FMU has no String variables")
        }
    })
}

/// # Safety
/// FMI 2.0: `vr` and `value` arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const f64,
) -> c_int {
    set_values(c, vr, n, value, Type::Real, |v| v)
}

/// # Safety
/// FMI 2.0: `vr` and `value` arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const c_int,
) -> c_int {
    set_values(c, vr, n, value, Type::Integer, f64::from)
}

/// # Safety
/// FMI 2.0: `vr` and `value` arrays of `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const c_int,
) -> c_int {
    set_values(c, vr, n, value, Type::Boolean, |v| f64::from(v != 0))
}

/// No String variables.
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    _vr: *const u32,
    n: usize,
    _value: *const *const c_char,
) -> c_int {
    with_instance(c, |i| {
        if n == 0 {
            OK
        } else {
            i.fail("fmi2SetString: this FMU has no String variables")
        }
    })
}

/// A copy of the model (and its time): `fmi2SetFMUstate` returns to it.
///
/// # Safety
/// `state` a valid pointer to an `fmi2FMUstate` (null or one this FMU made).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    with_instance(c, |i| {
        let Some(slot) = state.as_mut() else {
            return i.fail("fmi2GetFMUstate: null FMUstate pointer");
        };
        let saved = i.save();
        match (*slot as *mut Saved).as_mut() {
            Some(old) => *old = saved,
            None => *slot = Box::into_raw(Box::new(saved)) as *mut c_void,
        }
        OK
    })
}

/// # Safety
/// `state` made by `fmi2GetFMUstate` of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> c_int {
    with_instance(c, |i| match (state as *const Saved).as_ref() {
        Some(s) => {
            i.restore(s);
            OK
        }
        None => i.fail("fmi2SetFMUstate: null FMUstate"),
    })
}

/// # Safety
/// `state` a valid pointer to an `fmi2FMUstate` made by `fmi2GetFMUstate`, or to null.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    with_instance(c, |_| {
        if let Some(slot) = state.as_mut() {
            if !slot.is_null() {
                drop(Box::from_raw(*slot as *mut Saved));
                *slot = std::ptr::null_mut();
            }
        }
        OK
    })
}

/// Not supported (canSerializeFMUstate = false).
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    _s: *mut c_void,
    _size: *mut usize,
) -> c_int {
    with_instance(c, |i| i.fail("serialising the FMU state is not supported"))
}

/// Not supported (canSerializeFMUstate = false).
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    _s: *mut c_void,
    _b: *mut c_char,
    _size: usize,
) -> c_int {
    with_instance(c, |i| i.fail("serialising the FMU state is not supported"))
}

/// Not supported (canSerializeFMUstate = false).
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    _b: *const c_char,
    _size: usize,
    _s: *mut *mut c_void,
) -> c_int {
    with_instance(c, |i| i.fail("serialising the FMU state is not supported"))
}

/// Not supported (providesDirectionalDerivative = false).
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknown: *const u32,
    _n_unknown: usize,
    _known: *const u32,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> c_int {
    with_instance(c, |i| i.fail("directional derivatives are not provided"))
}

/// Not supported (canInterpolateInputs = false, maxOutputDerivativeOrder = 0).
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> c_int {
    with_instance(c, |i| {
        i.fail("input derivatives are not used (canInterpolateInputs = false)")
    })
}

/// Not supported (maxOutputDerivativeOrder = 0).
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> c_int {
    with_instance(c, |i| i.fail("output derivatives are not provided"))
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current: f64,
    h: f64,
    _no_set_prior: c_int,
) -> c_int {
    with_instance(c, |i| i.do_step(current, h))
}

/// Steps complete synchronously: nothing to cancel.
///
/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> c_int {
    with_instance(c, |i| i.fail("fmi2CancelStep: steps are never pending"))
}

/// # Safety
/// `c` from `fmi2Instantiate`; `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, _kind: c_int, value: *mut c_int) -> c_int {
    with_instance(c, |i| match value.as_mut() {
        Some(v) => {
            *v = if i.mode == Mode::Error { ERROR } else { OK };
            OK
        }
        None => i.fail("fmi2GetStatus: null value"),
    })
}

/// `fmi2LastSuccessfulTime`: the FMU's time.
///
/// # Safety
/// `c` from `fmi2Instantiate`; `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    with_instance(c, |i| match (kind, value.as_mut()) {
        (2, Some(v)) => {
            *v = i.time();
            OK
        }
        _ => DISCARD,
    })
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> c_int {
    with_instance(c, |_| DISCARD)
}

/// `fmi2Terminated`: never asked for by the FMU.
///
/// # Safety
/// `c` from `fmi2Instantiate`; `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_int,
) -> c_int {
    with_instance(c, |_| match (kind, value.as_mut()) {
        (3, Some(v)) => {
            *v = 0;
            OK
        }
        _ => DISCARD,
    })
}

/// # Safety
/// `c` from `fmi2Instantiate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> c_int {
    with_instance(c, |_| DISCARD)
}

/// For the exporter (not FMI): the variables of FMU `kind` ("controller", "plant",
/// "winder") for the core config `config_json`, with the inputs' start values, as JSON
/// (`{"error": ...}` on a bad config). Free the text with `cr_fmu_free_text`.
///
/// # Safety
/// `kind` and `config_json` NUL-terminated strings.
#[no_mangle]
pub unsafe extern "C" fn cr_fmu_describe(
    kind: *const c_char,
    config_json: *const c_char,
) -> *mut c_char {
    let answer = catch_unwind(AssertUnwindSafe(|| {
        let name = text(kind);
        let kind = Kind::parse(&name).ok_or_else(|| format!("unknown FMU kind '{name}'"))?;
        let json: serde_json::Value =
            serde_json::from_str(&text(config_json)).map_err(|e| format!("config: {e}"))?;
        describe(kind, &json)
    }))
    .unwrap_or_else(|p| Err(format!("internal error: {}", message_of(&*p))));
    let json = answer.unwrap_or_else(|e| serde_json::json!({ "error": e }));
    CString::new(json.to_string())
        .unwrap_or_default()
        .into_raw()
}

/// Free a text of `cr_fmu_describe`.
///
/// # Safety
/// `p` null or from `cr_fmu_describe`, freed once.
#[no_mangle]
pub unsafe extern "C" fn cr_fmu_free_text(p: *mut c_char) {
    if !p.is_null() {
        drop(CString::from_raw(p));
    }
}

#[cfg(test)]
mod tests;
