//! One FMU instance: its resources (kind, core config, parameter records), the FMI 2.0 state
//! machine (instantiated → initialisation → step mode), parameters checked against their
//! ranges when set, the model built when initialisation ends, and the log.

use std::ffi::{c_char, c_int, c_void, CString};
use std::path::{Path, PathBuf};

use contactroll_dynamics::cosim::samples_in_step;
use contactroll_dynamics::Config;
use serde::Deserialize;
use serde_json::Value as Json;

use crate::models::{Model, Value};
use crate::variables::{signal, signals, Causality, Kind, Signal, Type, FIRST_PARAMETER};

/// `fmi2Status`.
pub const OK: c_int = 0;
pub const WARNING: c_int = 1;
pub const ERROR: c_int = 3;

/// `fmi2CallbackLogger` (variadic in C; called here with a message that holds no `%`).
pub type Logger = unsafe extern "C" fn(
    env: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
    ...
);

/// `fmi3LogMessageCallback`.
pub type Logger3 = unsafe extern "C" fn(
    env: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
);

/// Where the log goes: the importer's FMI 2.0 or FMI 3.0 logger and its environment.
#[derive(Clone, Copy)]
pub enum LogSink {
    None,
    Fmi2(Logger, *mut c_void),
    Fmi3(Logger3, *mut c_void),
}

impl LogSink {
    /// The sink of FMI 2.0 callbacks.
    pub fn of_fmi2(callbacks: Option<&CallbackFunctions>) -> LogSink {
        match callbacks {
            Some(CallbackFunctions {
                logger: Some(l),
                component_environment,
                ..
            }) => LogSink::Fmi2(*l, *component_environment),
            _ => LogSink::None,
        }
    }
}

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: *const c_void,
    pub free_memory: *const c_void,
    pub step_finished: *const c_void,
    pub component_environment: *mut c_void,
}

/// A parameter record of `resources/fmu.json`, from the parameter table: the dotted name is
/// the path in the core config; `min`/`max` null is infinite.
#[derive(Clone, Debug, Deserialize)]
pub struct Parameter {
    pub name: String,
    pub unit: String,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub min_closed: bool,
    pub max_closed: bool,
}

impl Parameter {
    fn allows(&self, v: f64) -> bool {
        let lo = self.min.unwrap_or(f64::NEG_INFINITY);
        let hi = self.max.unwrap_or(f64::INFINITY);
        let lo_ok = if self.min_closed { v >= lo } else { v > lo };
        let hi_ok = if self.max_closed { v <= hi } else { v < hi };
        lo_ok && hi_ok // false for NaN
    }

    fn range(&self) -> String {
        let end = |x: Option<f64>, inf: &str| x.map_or(inf.to_string(), |x| format!("{x}"));
        format!(
            "{}{}, {}{} {}",
            if self.min_closed { "[" } else { "(" },
            end(self.min, "-inf"),
            end(self.max, "inf"),
            if self.max_closed { "]" } else { ")" },
            self.unit
        )
    }

    fn pointer(&self) -> String {
        format!("/{}", self.name.replace('.', "/"))
    }
}

/// `resources/fmu.json`, written by `contactroll export-fmu`.
#[derive(Debug, Deserialize)]
pub struct Resources {
    pub kind: String,
    pub guid: String,
    /// The scenario's core config (the JSON `contactroll.simulate` hands the core).
    pub config: Json,
    pub parameters: Vec<Parameter>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// A step failed (a diverging state): only free/reset from here.
    Error,
}

/// What `fmi2GetFMUstate` saves.
#[derive(Clone)]
pub struct Saved {
    model: Model,
    samples: u64,
    mode: Mode,
}

pub struct Instance {
    name: CString,
    sink: LogSink,
    debug_logging: bool,
    pub kind: Kind,
    resources: Resources,
    /// The core config as it will be built: the scenario's, the experiment's times.
    config: Json,
    parameter_values: Vec<f64>,
    /// Inputs set before the model is built (applied when initialisation ends).
    pending_inputs: Vec<(Signal, Value)>,
    model: Model,
    pub mode: Mode,
    start: f64,
    sample_time: f64,
    /// Controller samples stepped since the start.
    samples: u64,
}

/// The path of a `file:` URI (`file:///a/b%20c/`, `file:/a/b`), percent-decoded.
pub fn uri_path(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// Read `dir/fmu.json`.
pub fn read_resources(dir: &Path) -> Result<Resources, String> {
    let path = dir.join("fmu.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read the FMU's resources {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn build_config(json: &Json) -> Result<Config, String> {
    Config::from_json(&json.to_string()).map_err(|e| e.to_string())
}

impl Instance {
    pub fn new(
        name: &str,
        guid: &str,
        resources: Resources,
        sink: LogSink,
        debug_logging: bool,
    ) -> Result<Instance, String> {
        let kind = Kind::parse(&resources.kind)
            .ok_or_else(|| format!("resources: unknown FMU kind '{}'", resources.kind))?;
        if guid != resources.guid {
            return Err(format!(
                "fmuGUID {guid} is not this FMU's {} (modelDescription.xml and resources differ)",
                resources.guid
            ));
        }
        let config = resources.config.clone();
        let parameter_values = resources
            .parameters
            .iter()
            .map(|p| {
                config
                    .pointer(&p.pointer())
                    .and_then(Json::as_f64)
                    .ok_or_else(|| format!("resources: parameter {} not in the config", p.name))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let c = build_config(&config)?;
        let model = Model::new(kind, &c).map_err(|e| e.to_string())?;
        Ok(Instance {
            name: CString::new(name.replace('\0', "")).unwrap_or_default(),
            sink,
            debug_logging,
            kind,
            start: c.time.start,
            sample_time: c.time.sample_time,
            resources,
            config,
            parameter_values,
            pending_inputs: Vec::new(),
            model,
            mode: Mode::Instantiated,
            samples: 0,
        })
    }

    /// Log `message` (warnings and errors always, the rest when debug logging is on).
    pub fn log(&self, status: c_int, message: &str) {
        if status < WARNING && !self.debug_logging {
            return;
        }
        // SAFETY: the logger and environment the importer gave at instantiation.
        unsafe {
            log_to(
                self.sink,
                &self.name,
                status,
                match status {
                    ERROR.. => "logStatusError",
                    WARNING => "logStatusWarning",
                    _ => "logAll",
                },
                message,
            )
        };
    }

    /// Log an error and return `fmi2Error`.
    pub fn fail(&self, message: &str) -> c_int {
        self.log(ERROR, message);
        ERROR
    }

    pub fn set_debug_logging(&mut self, on: bool) {
        self.debug_logging = on;
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> c_int {
        if self.mode != Mode::Instantiated {
            return self.fail("fmi2SetupExperiment: only before fmi2EnterInitializationMode");
        }
        if !start.is_finite() {
            return self.fail(&format!(
                "fmi2SetupExperiment: startTime {start} is not finite"
            ));
        }
        let end = stop
            .filter(|s| *s > start)
            .unwrap_or(start + self.sample_time);
        self.config["time"]["start"] = start.into();
        self.config["time"]["end"] = end.into();
        self.start = start;
        OK
    }

    pub fn enter_initialization(&mut self) -> c_int {
        if self.mode != Mode::Instantiated {
            return self.fail("fmi2EnterInitializationMode: not in the instantiated state");
        }
        self.mode = Mode::Initialization;
        OK
    }

    /// Build the model with the parameters and inputs set so far.
    pub fn exit_initialization(&mut self) -> c_int {
        if self.mode != Mode::Initialization {
            return self.fail("fmi2ExitInitializationMode: not in initialization mode");
        }
        let mut json = self.config.clone();
        for (p, v) in self.resources.parameters.iter().zip(&self.parameter_values) {
            if let Some(slot) = json.pointer_mut(&p.pointer()) {
                *slot = (*v).into();
            }
        }
        let is_command = |s: Signal| crate::variables::command_of(s).is_some();
        let mut warnings = Vec::new();
        let model = build_config(&json).and_then(|c| {
            let mut m = Model::new(self.kind, &c).map_err(|e| e.to_string())?;
            // The inputs, the start from them, then the commands given so far.
            for &(s, v) in self.pending_inputs.iter().filter(|(s, _)| !is_command(*s)) {
                m.set(s, v);
            }
            m.restart();
            for &(s, v) in self.pending_inputs.iter().filter(|(s, _)| is_command(*s)) {
                let name = crate::variables::info(s).0;
                warnings.extend(m.set(s, v).map(|w| format!("{name}: {w}")));
            }
            Ok(m)
        });
        for w in &warnings {
            self.log(WARNING, w);
        }
        match model {
            Ok(m) => {
                self.model = m;
                self.pending_inputs.clear();
                self.samples = 0;
                self.mode = Mode::Step;
                OK
            }
            Err(e) => self.fail(&format!("the model cannot be built: {e}")),
        }
    }

    pub fn terminate(&mut self) -> c_int {
        self.mode = Mode::Terminated;
        OK
    }

    /// Back to the instantiated state with the resources' config and parameters.
    pub fn reset(&mut self) -> c_int {
        let fresh = Resources {
            kind: self.resources.kind.clone(),
            guid: self.resources.guid.clone(),
            config: self.resources.config.clone(),
            parameters: self.resources.parameters.clone(),
        };
        match Instance::new(
            &self.name.to_string_lossy(),
            &fresh.guid.clone(),
            fresh,
            self.sink,
            self.debug_logging,
        ) {
            Ok(i) => {
                *self = i;
                OK
            }
            Err(e) => self.fail(&e),
        }
    }

    fn parameter_index(&self, vr: u32) -> Option<usize> {
        let i = usize::try_from(vr.checked_sub(FIRST_PARAMETER)?).ok()?;
        (i < self.parameter_values.len()).then_some(i)
    }

    /// The variable's name (for messages).
    fn name_of(&self, vr: u32) -> String {
        if let Some(i) = self.parameter_index(vr) {
            return self.resources.parameters[i].name.clone();
        }
        match signal(self.kind, vr) {
            Some((s, _)) => crate::variables::info(s).0.to_string(),
            None => format!("value reference {vr}"),
        }
    }

    /// The value of `vr`, checking its type (vr 0: the time, FMI 3.0's independent variable).
    pub fn get(&self, vr: u32, want: Type) -> Result<Value, String> {
        if vr == 0 && want == Type::Real {
            return Ok(self.time());
        }
        if let Some(i) = self.parameter_index(vr) {
            return if want == Type::Real {
                Ok(self.parameter_values[i])
            } else {
                Err(format!("{} is a Real", self.name_of(vr)))
            };
        }
        let (s, _) = signal(self.kind, vr)
            .ok_or_else(|| format!("value reference {vr} is no variable of this FMU"))?;
        let (name, t, _, _) = crate::variables::info(s);
        if t != want {
            return Err(format!("{name} is not of the type asked for ({t:?})"));
        }
        if let Some(&(_, v)) = self.pending_inputs.iter().rev().find(|(p, _)| *p == s) {
            return Ok(v);
        }
        self.model
            .get(s)
            .ok_or_else(|| format!("{name} has no value in this FMU"))
    }

    /// Set `vr` to `v`: a parameter before initialisation ends, checked against its range; an
    /// input at any time, finite. `Ok(Some(warning))`: a command input whose command the
    /// drive's state refused (counted in `commands_refused`; nothing else changed).
    pub fn set(&mut self, vr: u32, v: Value, given: Type) -> Result<Option<String>, String> {
        let name = self.name_of(vr);
        if let Some(i) = self.parameter_index(vr) {
            let p = &self.resources.parameters[i];
            if given != Type::Real {
                return Err(format!("{name} is a Real"));
            }
            if !matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
                return Err(format!(
                    "{name} is a fixed parameter: set it before fmi2ExitInitializationMode"
                ));
            }
            if !p.allows(v) {
                return Err(format!(
                    "{name} = {v} is outside the allowed range {}",
                    p.range()
                ));
            }
            self.parameter_values[i] = v;
            return Ok(None);
        }
        let (s, causality) = signal(self.kind, vr)
            .ok_or_else(|| format!("value reference {vr} is no variable of this FMU"))?;
        let (_, t, unit, _) = crate::variables::info(s);
        if causality != Causality::Input {
            return Err(format!("{name} is an output: it cannot be set"));
        }
        if t != given {
            return Err(format!("{name} is not of the type given ({t:?})"));
        }
        if !v.is_finite() {
            return Err(format!("input {name} = {v} {unit} is not finite"));
        }
        match self.mode {
            Mode::Instantiated | Mode::Initialization => {
                self.pending_inputs.push((s, v));
                Ok(None)
            }
            Mode::Step => Ok(self.model.set(s, v).map(|w| format!("{name}: {w}"))),
            Mode::Terminated | Mode::Error => {
                Err(format!("{name}: the FMU is terminated or failed"))
            }
        }
    }

    /// The FMU's time: the start plus the samples stepped.
    pub fn time(&self) -> f64 {
        self.model.time(self.start, self.sample_time, self.samples)
    }

    pub fn do_step(&mut self, current: f64, h: f64) -> c_int {
        if self.mode != Mode::Step {
            return self.fail(
                "fmi2DoStep: not in step mode (initialisation not ended, or terminated or failed)",
            );
        }
        let samples = match samples_in_step(h, self.sample_time) {
            Ok(n) => n,
            Err(e) => return self.fail(&e.to_string()),
        };
        if self.kind == Kind::Controller && samples != 1 {
            return self.fail(&format!(
                "communication step size {h} s: the controller FMU steps at its sample time \
                 {} s only (its fixed communication step)",
                self.sample_time
            ));
        }
        let now = self.time();
        if (current - now).abs() > 1e-3 * self.sample_time {
            return self.fail(&format!(
                "currentCommunicationPoint {current} s is not the FMU's time {now} s"
            ));
        }
        match self.model.step(samples) {
            Ok(()) => {
                self.samples += samples;
                OK
            }
            Err(e) => {
                self.mode = Mode::Error;
                self.fail(&e.to_string())
            }
        }
    }

    pub fn save(&self) -> Saved {
        Saved {
            model: self.model.clone(),
            samples: self.samples,
            mode: self.mode,
        }
    }

    pub fn restore(&mut self, s: &Saved) {
        self.model = s.model.clone();
        self.samples = s.samples;
        self.mode = s.mode;
    }
}

/// Log through the importer's logger (if any). `%` would be read as a format by a C logger:
/// it is written out.
///
/// # Safety
/// `sink` the importer's logger with its environment.
pub unsafe fn log_to(sink: LogSink, name: &CString, status: c_int, category: &str, message: &str) {
    let text = CString::new(message.replace('%', " percent").replace('\0', "")).unwrap_or_default();
    let category = CString::new(category).unwrap_or_default();
    // The importer's logger, called with valid NUL-terminated strings and no format
    // directive in the message.
    match sink {
        LogSink::None => {}
        LogSink::Fmi2(logger, env) => {
            logger(env, name.as_ptr(), status, category.as_ptr(), text.as_ptr())
        }
        LogSink::Fmi3(logger, env) => logger(env, status, category.as_ptr(), text.as_ptr()),
    }
}

/// The inputs' start values and the variables of `kind` for the core config `json`.
pub fn describe(kind: Kind, json: &Json) -> Result<Json, String> {
    let c = build_config(json)?;
    let model = Model::new(kind, &c).map_err(|e| e.to_string())?;
    let variables: Vec<crate::variables::Described> = signals(kind)
        .into_iter()
        .enumerate()
        .map(|(i, (s, causality))| {
            let (name, type_, unit, description) = crate::variables::info(s);
            crate::variables::Described {
                name,
                value_reference: i as u32 + 1,
                type_,
                causality,
                unit,
                description,
                start: (causality == Causality::Input)
                    .then(|| model.get(s))
                    .flatten(),
            }
        })
        .collect();
    Ok(serde_json::json!({
        "sample_time": c.time.sample_time,
        "start_time": c.time.start,
        "stop_time": c.time.end,
        "variables": variables,
    }))
}
