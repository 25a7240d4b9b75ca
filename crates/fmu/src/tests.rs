//! The FMI functions called as an importer would, on a small winder.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::Mutex;

use super::*;
use instance::Resources;

/// A small winder (2 kN sine on the contact roll) and two parameter records.
fn resources(kind: &str) -> Resources {
    serde_json::from_str(&format!(
        r#"{{"kind": "{kind}", "guid": "{{test}}", "parameters": [
            {{"name": "plant.contact_roll_mass", "unit": "kg", "min": 0.0, "max": null,
              "min_closed": false, "max_closed": false}},
            {{"name": "drive.peak_force", "unit": "N", "min": 0.0, "max": null,
              "min_closed": false, "max_closed": true}},
            {{"name": "drive.velocity_limit", "unit": "m/s", "min": 0.0, "max": null,
              "min_closed": false, "max_closed": true}}],
          "config": {{
            "record": {{"every": 1, "windows": []}},
            "time": {{"start": 10.0, "end": 10.1, "sample_time": 125e-6, "substeps": 2}},
            "winding": {{"frozen": false, "core_radius": 0.15, "film_thickness": 14.8e-6,
                         "speed": 8.33, "width": 10.0, "film_density": 1390.0}},
            "nip": {{"radius": [0.15, 0.8], "stiffness": [8e6, 8.4e6], "damping": [5e3, 5.3e3]}},
            "plant": {{"mill_roll_mass": 8000.0, "contact_roll_mass": 1200.0,
                       "slider_mass": 600.0, "frame_mass": 4000.0,
                       "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 2e4,
                       "slider_stiffness": 5e8, "slider_damping": 4e4,
                       "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                       "contact_roll_radius": 0.15}},
            "drive": {{"force_set": 3000.0, "damping_constant": 5000.0, "count": 2,
                      "peak_force": 10000.0, "computation_delay": true,
                      "velocity_limit": 1e300}},
            "excitation": [{{"kind": "sine", "target": "contact_roll", "amplitude": 2000.0,
                             "frequency": 10.0}}]}}}}"#
    ))
    .unwrap()
}

static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// A logger as FMPy's ctypes callback is: the fixed arguments only (defining a variadic
/// function is not stable Rust; the fixed arguments are passed alike on x86-64 and AArch64).
unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    let text = CStr::from_ptr(message).to_string_lossy().into_owned();
    LOG.lock().unwrap().push(format!("{status}: {text}"));
}

fn callbacks() -> CallbackFunctions {
    CallbackFunctions {
        // SAFETY: see `logger`.
        logger: Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    c_int,
                    *const c_char,
                    *const c_char,
                ),
                instance::Logger,
            >(logger)
        }),
        allocate_memory: std::ptr::null(),
        free_memory: std::ptr::null(),
        step_finished: std::ptr::null(),
        component_environment: std::ptr::null_mut(),
    }
}

fn instance(kind: &str, f: &CallbackFunctions) -> *mut c_void {
    let inst = Instance::new(
        kind,
        "{test}",
        resources(kind),
        LogSink::of_fmi2(Some(f)),
        false,
    )
    .unwrap();
    Box::into_raw(Box::new(inst)) as *mut c_void
}

fn logged(needle: &str) -> bool {
    LOG.lock().unwrap().iter().any(|m| m.contains(needle))
}

fn value(c: *mut c_void, vr: u32) -> f64 {
    let mut v = 0.0;
    assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut v) }, OK);
    v
}

fn initialise(c: *mut c_void) {
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 10.0, 1, 10.1), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
    }
}

#[test]
fn a_bad_parameter_is_refused_with_an_error_naming_it() {
    let f = callbacks();
    let c = instance("plant", &f);
    let vr = variables::FIRST_PARAMETER;
    for bad in [-1200.0, f64::NAN, 0.0] {
        assert_eq!(unsafe { fmi2SetReal(c, &vr, 1, &bad) }, ERROR, "{bad}");
    }
    assert!(logged(
        "plant.contact_roll_mass = -1200 is outside the allowed range (0, inf) kg"
    ));
    assert!(logged("plant.contact_roll_mass = NaN"));
    assert_eq!(value(c, vr), 1200.0, "the old value stays");
    let good = 1500.0;
    assert_eq!(unsafe { fmi2SetReal(c, &vr, 1, &good) }, OK);
    initialise(c);
    assert_eq!(
        unsafe { fmi2SetReal(c, &vr, 1, &good) },
        ERROR,
        "fixed after init"
    );
    assert!(logged("plant.contact_roll_mass is a fixed parameter"));
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn a_panic_inside_is_an_error_of_the_instance_and_is_logged() {
    let f = callbacks();
    let c = instance("winder", &f);
    let status = unsafe { with_instance(c, |_| panic!("deliberate test panic")) };
    assert_eq!(status, ERROR);
    assert!(logged(
        "internal error (a bug of contactroll): deliberate test panic"
    ));
    assert_eq!(
        unsafe { fmi2DoStep(c, 10.0, 125e-6, 1) },
        ERROR,
        "failed for good"
    );
    assert_eq!(
        unsafe { fmi2DoStep(std::ptr::null_mut(), 10.0, 125e-6, 1) },
        ERROR
    );
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn the_controller_steps_at_its_sample_time_only() {
    let f = callbacks();
    let c = instance("controller", &f);
    initialise(c);
    assert_eq!(unsafe { fmi2DoStep(c, 10.0, 125e-6, 1) }, OK);
    assert_eq!(unsafe { fmi2DoStep(c, 10.000125, 250e-6, 1) }, ERROR);
    assert!(logged(
        "the controller FMU steps at its sample time 0.000125 s only"
    ));
    assert_eq!(unsafe { fmi2DoStep(c, 10.000125, 100e-6, 1) }, ERROR);
    assert!(logged("not a whole number of controller samples"));
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn a_saved_state_restored_gives_the_same_continuation() {
    let f = callbacks();
    let c = instance("winder", &f);
    initialise(c);
    let delta = 1 + variables::signals(Kind::Winder)
        .iter()
        .position(|(s, _)| *s == variables::Signal::Delta)
        .unwrap() as u32;
    unsafe {
        assert_eq!(fmi2DoStep(c, 10.0, 0.01, 1), OK);
        let mut saved: *mut c_void = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut saved), OK);
        assert_eq!(fmi2DoStep(c, 10.01, 0.02, 1), OK);
        let first = value(c, delta);
        assert_eq!(fmi2SetFMUstate(c, saved), OK);
        assert_eq!(fmi2DoStep(c, 10.01, 0.02, 1), OK);
        assert_eq!(value(c, delta), first);
        assert_eq!(fmi2FreeFMUstate(c, &mut saved), OK);
        assert!(saved.is_null());
        fmi2FreeInstance(c);
    }
}

#[test]
fn resource_uris_of_importers_are_read() {
    for uri in [
        "file:///tmp/a%20b/resources/",
        "file:/tmp/a b/resources/",
        "file://localhost/tmp/a%20b/resources/",
    ] {
        assert_eq!(
            uri_path(uri).unwrap(),
            std::path::PathBuf::from("/tmp/a b/resources/"),
            "{uri}"
        );
    }
    assert!(uri_path("http://x/").is_none());
}

fn vr_of(kind: Kind, name: &str) -> u32 {
    1 + variables::signals(kind)
        .iter()
        .position(|(s, _)| variables::info(*s).0 == name)
        .unwrap() as u32
}

#[test]
fn a_tripped_controller_is_acknowledged_through_its_input() {
    // A velocity limit of 1 m/s and a 1 mm jump of the encoder in one sample (8 m/s): the
    // drive trips, its force is 0; a rising edge of `acknowledge` leaves the error state.
    let f = callbacks();
    let c = instance("controller", &f);
    let limit = variables::FIRST_PARAMETER + 2;
    let one = 1.0;
    let (position, ack) = (
        vr_of(Kind::Controller, "position"),
        vr_of(Kind::Controller, "acknowledge"),
    );
    let (error, force) = (
        vr_of(Kind::Controller, "drive_error"),
        vr_of(Kind::Controller, "force_command"),
    );
    let flag = |vr: u32| {
        let mut b: c_int = -1;
        assert_eq!(unsafe { fmi2GetBoolean(c, &vr, 1, &mut b) }, OK);
        b
    };
    let set_flag = |vr: u32, v: c_int| assert_eq!(unsafe { fmi2SetBoolean(c, &vr, 1, &v) }, OK);
    unsafe {
        assert_eq!(fmi2SetReal(c, &limit, 1, &one), OK);
        initialise(c);
        let x = value(c, position);
        assert_eq!(fmi2DoStep(c, 10.0, 125e-6, 1), OK);
        assert_eq!(flag(error), 0);
        let jump = x + 1e-3;
        assert_eq!(fmi2SetReal(c, &position, 1, &jump), OK);
        assert_eq!(fmi2DoStep(c, 10.000125, 125e-6, 1), OK);
        assert_eq!(
            (flag(error), value(c, force)),
            (1, 0.0),
            "tripped, no force"
        );
        // Held there until the filtered speed has settled below the limit, still tripped.
        for k in 2..40 {
            assert_eq!(fmi2DoStep(c, 10.0 + k as f64 * 125e-6, 125e-6, 1), OK);
        }
        assert_eq!(flag(error), 1, "the error state holds");
        set_flag(ack, 1);
        assert_eq!(fmi2DoStep(c, 10.0 + 40.0 * 125e-6, 125e-6, 1), OK);
        assert_eq!(flag(error), 0, "acknowledged");
        // The command of the sample after acknowledging, one sample late (computation delay).
        assert_eq!(fmi2DoStep(c, 10.0 + 41.0 * 125e-6, 125e-6, 1), OK);
        let f = value(c, force);
        assert!(
            (f - 1500.0).abs() < 10.0,
            "pressing again with the set point: {f}"
        );
        fmi2FreeInstance(c);
    }
}

#[test]
fn commands_given_during_initialisation_act_from_the_first_step_refused_ones_are_warnings() {
    // The small winder presses from the start: Retract is taken, Enable refused (logged as a
    // warning naming the input, counted), and neither is lost to the start at the end of
    // initialisation.
    let f = callbacks();
    let c = instance("controller", &f);
    let vr = |name| vr_of(Kind::Controller, name);
    let integer = |vr: u32| {
        let mut v: c_int = -1;
        assert_eq!(unsafe { fmi2GetInteger(c, &vr, 1, &mut v) }, OK);
        v
    };
    let on: c_int = 1;
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 10.0, 1, 10.1), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2SetBoolean(c, &vr("retract"), 1, &on), OK);
        assert_eq!(
            fmi2SetBoolean(c, &vr("enable"), 1, &on),
            OK,
            "checked later"
        );
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert!(logged(
            "1: enable: command Enable refused in state Retract (nothing changed"
        ));
        assert_eq!(integer(vr("commands_refused")), 1);
        assert_eq!(fmi2DoStep(c, 10.0, 125e-6, 1), OK);
        assert_eq!(integer(vr("drive_state")), 4, "retracting");
        // Held high: no new edge, no new command; a second rising edge is one.
        assert_eq!(fmi2SetBoolean(c, &vr("enable"), 1, &on), OK);
        let off: c_int = 0;
        assert_eq!(fmi2SetBoolean(c, &vr("enable"), 1, &off), OK);
        assert_eq!(fmi2SetBoolean(c, &vr("enable"), 1, &on), WARNING);
        assert_eq!(integer(vr("commands_refused")), 2);
        fmi2FreeInstance(c);
    }
}
