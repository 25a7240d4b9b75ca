//! The core config: the validated scenario as a tree of SI floats (docs/scenario-format.md).
//! Python validates first and names fields; `validate` here guards the core on its own
//! (the C ABI, the twin and tests construct configs without Python).

use serde::Deserialize;

use crate::error::CoreError;

/// Longest simulated span (s) and largest recording (bytes) the core accepts.
pub const MAX_SPAN: f64 = 1e6;
pub const MAX_RECORDED_BYTES: f64 = 4.0 * 1024.0 * 1024.0 * 1024.0;
const RECORDED_COLUMNS: usize = crate::recorder::COLUMNS.len();

/// JSON has no infinity: values at or above this are read as +inf.
pub const JSON_INFINITY: f64 = 1e300;

fn inf() -> f64 {
    f64::INFINITY
}
fn one() -> usize {
    1
}
fn four() -> usize {
    4
}
fn yes() -> bool {
    true
}
fn two() -> usize {
    2
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default = "lumped")]
    pub model: String,
    pub time: TimeConfig,
    #[serde(default)]
    pub record: RecordConfig,
    pub winding: WindingConfig,
    pub nip: NipConfig,
    pub plant: PlantConfig,
    pub drive: DriveConfig,
    #[serde(default)]
    pub initial: InitialConfig,
    #[serde(default)]
    pub excitation: Vec<ExcitationConfig>,
    #[serde(default)]
    pub schedule: Vec<ScheduleEntry>,
    /// The drive's state machine (`[operation]`) and the scripted commands (`[[command]]`).
    #[serde(default)]
    pub operation: crate::operation::OperationConfig,
    #[serde(default)]
    pub command: Vec<crate::operation::CommandEntry>,
    /// The beams, contact line and drives of `model = "distributed"` (crate::distributed).
    #[serde(default)]
    pub distributed: Option<crate::distributed::DistributedConfig>,
}

/// The allowed values of `model`.
pub const MODELS: [&str; 2] = ["lumped", "distributed"];

fn lumped() -> String {
    "lumped".into()
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeConfig {
    #[serde(default)]
    pub start: f64,
    pub end: f64,
    #[serde(default = "default_sample_time")]
    pub sample_time: f64,
    #[serde(default = "four")]
    pub substeps: usize,
    #[serde(default)]
    pub analysis_window: Option<[f64; 2]>,
    /// Plant integration between samples: "auto" (the exact transition matrix while the nip
    /// is surely closed and linear, RK4 with located events otherwise) or "rk4" (always RK4).
    #[serde(default = "auto")]
    pub stepper: String,
    /// Threads a long lumped batch run is split over in time (`crate::parallel`): 1 runs
    /// sequentially (the default), 0 takes the available cores; at most `MAX_THREADS`.
    #[serde(default = "one")]
    pub threads: usize,
}

/// The most threads `time.threads` may ask for.
pub const MAX_THREADS: usize = 64;

/// The allowed values of `time.stepper`.
pub const STEPPERS: [&str; 2] = ["auto", "rk4"];

fn auto() -> String {
    "auto".into()
}

fn default_sample_time() -> f64 {
    125e-6
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordConfig {
    #[serde(default = "one")]
    pub every: usize,
    #[serde(default)]
    pub windows: Vec<[f64; 2]>,
}

impl Default for RecordConfig {
    fn default() -> Self {
        RecordConfig {
            every: 1,
            windows: Vec::new(),
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindingConfig {
    #[serde(default)]
    pub frozen: bool,
    pub core_radius: f64,
    pub film_thickness: f64,
    pub speed: f64,
    pub width: f64,
    pub film_density: f64,
    /// Diameter of the full roll, m: where Python's analyses over the winding stop; the core
    /// does not use it.
    #[serde(default)]
    pub final_diameter: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NipConfig {
    pub radius: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub damping: Vec<f64>,
    /// Provenance of tables derived from a stack-test law (Python's `contactroll.film`);
    /// the core uses the tables only.
    #[serde(default)]
    pub material: Option<String>,
    #[serde(default)]
    pub depth: Option<f64>,
    #[serde(default)]
    pub pressing_force: Option<f64>,
    /// Provenance of tables derived from a user's own stack test (Python's `contactroll.film`):
    /// K1 (Pa), K2, loss factor and its reference frequency (Hz).
    #[serde(default)]
    pub stack_k1: Option<f64>,
    #[serde(default)]
    pub stack_k2: Option<f64>,
    #[serde(default)]
    pub loss_factor: Option<f64>,
    #[serde(default)]
    pub loss_reference_frequency: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    pub mill_roll_mass: f64,
    pub contact_roll_mass: f64,
    pub slider_mass: f64,
    pub frame_mass: f64,
    pub mill_roll_stiffness: f64,
    pub mill_roll_damping: f64,
    pub slider_stiffness: f64,
    pub slider_damping: f64,
    pub frame_stiffness: f64,
    pub frame_damping: f64,
    pub contact_roll_radius: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveConfig {
    #[serde(default = "two")]
    pub count: usize,
    #[serde(default)]
    pub force_set: f64,
    #[serde(default = "inf")]
    pub force_ramp: f64,
    #[serde(default)]
    pub damping_constant: f64,
    #[serde(default = "yes")]
    pub damping_enabled: bool,
    #[serde(default)]
    pub integral_time: f64,
    #[serde(default = "d_encoder")]
    pub encoder_resolution: f64,
    #[serde(default = "d_speed_filter")]
    pub speed_filter_time_constant: f64,
    #[serde(default = "d_suppression")]
    pub suppression_time_constant: f64,
    #[serde(default = "inf")]
    pub peak_force: f64,
    #[serde(default = "inf")]
    pub continuous_force: f64,
    #[serde(default = "d_thermal")]
    pub thermal_time_constant: f64,
    #[serde(default = "d_derating")]
    pub standstill_derating: f64,
    #[serde(default = "d_standstill_speed")]
    pub standstill_speed: f64,
    #[serde(default = "inf")]
    pub velocity_limit: f64,
    #[serde(default = "d_bandwidth")]
    pub current_loop_bandwidth: f64,
    #[serde(default = "yes")]
    pub computation_delay: bool,
    #[serde(default)]
    pub force_ripple: f64,
    #[serde(default = "d_ripple_period")]
    pub ripple_period: f64,
    // The drive kind and the conventional drives' fields (crate::drive, docs/parameters.md).
    #[serde(default = "crate::drive::d_type", rename = "type")]
    pub kind: String,
    #[serde(default = "crate::drive::d_moving_mass")]
    pub moving_mass: f64,
    #[serde(default)]
    pub backlash: f64,
    #[serde(default = "crate::drive::d_place")]
    pub backlash_place: String,
    #[serde(default)]
    pub wear_rate: f64,
    #[serde(default)]
    pub operating_hours: f64,
    #[serde(default = "crate::drive::d_contact_stiffness")]
    pub contact_stiffness: f64,
    #[serde(default = "crate::drive::d_contact_damping")]
    pub contact_damping: f64,
    #[serde(default)]
    pub coulomb_friction: f64,
    #[serde(default)]
    pub breakaway_friction: f64,
    #[serde(default = "crate::drive::d_stribeck_velocity")]
    pub stribeck_velocity: f64,
    #[serde(default)]
    pub viscous_friction: f64,
    #[serde(default = "crate::drive::d_bore")]
    pub bore: f64,
    #[serde(default = "crate::drive::d_rod")]
    pub rod: f64,
    #[serde(default = "crate::drive::d_stroke")]
    pub stroke: f64,
    #[serde(default = "crate::drive::d_stroke_position")]
    pub stroke_position: f64,
    #[serde(default = "crate::drive::d_dead_volume")]
    pub dead_volume_a: f64,
    #[serde(default = "crate::drive::d_dead_volume")]
    pub dead_volume_b: f64,
    #[serde(default = "crate::drive::d_back_pressure")]
    pub back_pressure: f64,
    #[serde(default = "crate::drive::d_polytropic_index")]
    pub polytropic_index: f64,
    #[serde(default = "crate::drive::d_regulator_time_constant")]
    pub regulator_time_constant: f64,
    #[serde(default = "crate::drive::d_regulator_conductance")]
    pub regulator_conductance: f64,
    #[serde(default)]
    pub damper_damping: f64,
    #[serde(default = "crate::drive::d_bulk_modulus")]
    pub bulk_modulus: f64,
    #[serde(default = "crate::drive::d_valve_time_constant")]
    pub valve_time_constant: f64,
    #[serde(default = "crate::drive::d_valve_conductance")]
    pub valve_conductance: f64,
    #[serde(default)]
    pub leakage: f64,
    #[serde(default)]
    pub cylinder_damping: f64,
    #[serde(default = "crate::drive::d_spring_rate")]
    pub spring_rate: f64,
    #[serde(default = "crate::drive::d_spring_prestress")]
    pub spring_prestress: f64,
    #[serde(default = "crate::drive::d_spindle_time_constant")]
    pub spindle_time_constant: f64,
}

fn d_encoder() -> f64 {
    1e-6
}
fn d_speed_filter() -> f64 {
    0.5e-3
}
fn d_suppression() -> f64 {
    2.0
}
fn d_thermal() -> f64 {
    30.0
}
fn d_derating() -> f64 {
    0.7
}
fn d_standstill_speed() -> f64 {
    0.01
}
fn d_bandwidth() -> f64 {
    1000.0
}
fn d_ripple_period() -> f64 {
    0.032
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    #[serde(default = "yes")]
    pub equilibrium: bool,
}

impl Default for InitialConfig {
    fn default() -> Self {
        InitialConfig { equilibrium: true }
    }
}

/// Where an excitation acts.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    MillRoll,
    ContactRoll,
    Slider,
    Frame,
    /// Displacement of the wound-roll surface toward the contact roll (adds to delta).
    Surface,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SweepLaw {
    Linear,
    Log,
}

fn d_target() -> Target {
    Target::ContactRoll
}
fn d_surface() -> Target {
    Target::Surface
}
fn d_duty() -> f64 {
    0.5
}
fn d_law() -> SweepLaw {
    SweepLaw::Linear
}

/// One excitation signal; they add.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ExcitationConfig {
    Sine {
        #[serde(default = "d_target")]
        target: Target,
        amplitude: f64,
        frequency: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
        /// Raised-cosine fade-in of the amplitude over this time from the start, s (0: the
        /// sine switches on at once): a persistent disturbance without a switch-on transient.
        #[serde(default)]
        fade_in: f64,
    },
    Sweep {
        #[serde(default = "d_target")]
        target: Target,
        amplitude: f64,
        f_start: f64,
        f_stop: f64,
        #[serde(default = "d_law")]
        law: SweepLaw,
        #[serde(default)]
        start: f64,
        stop: f64,
    },
    Multisine {
        #[serde(default = "d_target")]
        target: Target,
        frequencies: Vec<f64>,
        amplitudes: Vec<f64>,
        #[serde(default)]
        phases: Vec<f64>,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    Noise {
        #[serde(default = "d_target")]
        target: Target,
        amplitude: f64,
        band: [f64; 2],
        #[serde(default)]
        seed: u64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    Rectangle {
        #[serde(default = "d_target")]
        target: Target,
        amplitude: f64,
        frequency: f64,
        #[serde(default = "d_duty")]
        duty: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    Triangle {
        #[serde(default = "d_target")]
        target: Target,
        amplitude: f64,
        frequency: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    Step {
        #[serde(default = "d_target")]
        target: Target,
        amplitude: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    Impulse {
        #[serde(default = "d_target")]
        target: Target,
        impulse: f64,
        #[serde(default)]
        duration: Option<f64>,
        #[serde(default)]
        start: f64,
    },
    FilmStack {
        #[serde(default = "d_surface")]
        target: Target,
        height: f64,
        arc_length: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    Runout {
        #[serde(default = "d_surface")]
        target: Target,
        amplitude: f64,
        #[serde(default = "one_f")]
        harmonic: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
    /// Mass unbalance of a roll: the force m·e·ω²·sin(θ + phase) on the roll it sits on
    /// (`mill_roll`: the wound roll, ω = v/R_W(t); `contact_roll`: ω = v/R_CW).
    Unbalance {
        #[serde(default = "d_mill_roll")]
        target: Target,
        /// m·e, kg·m.
        unbalance: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        start: f64,
        #[serde(default = "inf")]
        stop: f64,
    },
}

fn one_f() -> f64 {
    1.0
}
fn d_mill_roll() -> Target {
    Target::MillRoll
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleEntry {
    pub time: f64,
    #[serde(default)]
    pub force_set: Option<f64>,
    #[serde(default)]
    pub damping_constant: Option<f64>,
    #[serde(default)]
    pub damping_enabled: Option<bool>,
    /// true: acknowledge the drives' error state (leave a trip) at this entry.
    #[serde(default)]
    pub acknowledge: Option<bool>,
}

fn fix_inf(x: &mut f64) {
    if *x >= JSON_INFINITY {
        *x = f64::INFINITY;
    }
}

pub(crate) fn check(ok: bool, field: &str, value: f64, range: &str) -> Result<(), CoreError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(CoreError::Config(format!(
            "{field}: {value} is outside the allowed range {range}"
        )))
    }
}

pub(crate) fn positive(field: &str, v: f64) -> Result<(), CoreError> {
    check(v > 0.0 && v.is_finite(), field, v, "(0, inf)")
}

pub(crate) fn non_negative(field: &str, v: f64) -> Result<(), CoreError> {
    check(v >= 0.0 && v.is_finite(), field, v, "[0, inf)")
}

impl Config {
    /// Parse the JSON core config and check what the core relies on.
    pub fn from_json(json: &str) -> Result<Config, CoreError> {
        let mut c: Config =
            serde_json::from_str(json).map_err(|e| CoreError::Config(format!("config: {e}")))?;
        c.normalise();
        c.validate()?;
        Ok(c)
    }

    fn normalise(&mut self) {
        let d = &mut self.drive;
        for x in [
            &mut d.force_ramp,
            &mut d.peak_force,
            &mut d.continuous_force,
            &mut d.velocity_limit,
            &mut d.current_loop_bandwidth,
            &mut d.thermal_time_constant,
        ] {
            fix_inf(x);
        }
        self.operation.normalise();
        for e in &mut self.excitation {
            match e {
                ExcitationConfig::Sine { stop, .. }
                | ExcitationConfig::Multisine { stop, .. }
                | ExcitationConfig::Noise { stop, .. }
                | ExcitationConfig::Rectangle { stop, .. }
                | ExcitationConfig::Triangle { stop, .. }
                | ExcitationConfig::Step { stop, .. }
                | ExcitationConfig::FilmStack { stop, .. }
                | ExcitationConfig::Runout { stop, .. }
                | ExcitationConfig::Unbalance { stop, .. }
                | ExcitationConfig::Sweep { stop, .. } => fix_inf(stop),
                ExcitationConfig::Impulse { .. } => {}
            }
        }
    }

    pub fn validate(&self) -> Result<(), CoreError> {
        let t = &self.time;
        if !MODELS.contains(&self.model.as_str()) {
            return Err(CoreError::Config(format!(
                "model: '{}' is not one of {MODELS:?}",
                self.model
            )));
        }
        match (&self.distributed, self.model.as_str()) {
            (Some(d), "distributed") => d.validate(self.winding.width, self.excitation.len())?,
            (None, "distributed") => {
                return Err(CoreError::Config(
                    "distributed: missing (model = \"distributed\" needs the section)".into(),
                ))
            }
            _ => {}
        }
        check(
            t.start.is_finite() && (t.start >= 0.0 || self.winding.frozen),
            "time.start",
            t.start,
            "[0, inf) s (negative only with winding.frozen)",
        )?;
        check(
            t.end > t.start && t.end.is_finite(),
            "time.end",
            t.end,
            "(time.start, inf)",
        )?;
        check(
            t.sample_time >= 1e-6 && t.sample_time <= 0.01,
            "time.sample_time",
            t.sample_time,
            "[1e-6, 0.01] s",
        )?;
        check(
            t.sample_time < t.end - t.start,
            "time.sample_time",
            t.sample_time,
            "below the simulated span",
        )?;
        check(
            t.end - t.start <= MAX_SPAN,
            "time.end",
            t.end,
            "at most 1e6 s after time.start (11.6 days: hours of winding fit many times)",
        )?;
        let samples = (t.end - t.start) / t.sample_time;
        let rows = if self.record.windows.is_empty() {
            samples
        } else {
            self.record
                .windows
                .iter()
                .map(|w| (w[1].min(t.end) - w[0].max(t.start)).max(0.0) / t.sample_time)
                .sum()
        } / self.record.every.max(1) as f64;
        check(
            rows * (RECORDED_COLUMNS as f64) * 8.0 <= MAX_RECORDED_BYTES,
            "record.every",
            self.record.every as f64,
            "large enough to record at most 4 GiB (or give record.windows)",
        )?;
        if !STEPPERS.contains(&t.stepper.as_str()) {
            return Err(CoreError::Config(format!(
                "time.stepper: '{}' is not one of {:?}",
                t.stepper, STEPPERS
            )));
        }
        check(
            (1..=1000).contains(&t.substeps),
            "time.substeps",
            t.substeps as f64,
            "[1, 1000]",
        )?;
        check(
            t.threads <= MAX_THREADS,
            "time.threads",
            t.threads as f64,
            &format!("[0, {MAX_THREADS}] (0: the available cores, 1: sequential)"),
        )?;
        check(
            self.record.every >= 1,
            "record.every",
            self.record.every as f64,
            "[1, inf)",
        )?;
        // The ranges of python/contactroll/parameters.py: the core guards itself too.
        let w = &self.winding;
        let within = |field: &str, v: f64, lo: f64, hi: f64, range: &str| {
            check(
                v >= lo && v <= hi && !(lo == 0.0 && v == 0.0),
                field,
                v,
                range,
            )
        };
        within("winding.core_radius", w.core_radius, 0.0, 2.0, "(0, 2] m")?;
        within(
            "winding.film_thickness",
            w.film_thickness,
            1e-7,
            1e-3,
            "[1e-7, 1e-3] m",
        )?;
        check(
            (0.0..=20.0).contains(&w.speed),
            "winding.speed",
            w.speed,
            "[0, 20] m/s",
        )?;
        within("winding.width", w.width, 0.0, 12.0, "(0, 12] m")?;
        within(
            "winding.film_density",
            w.film_density,
            0.0,
            5000.0,
            "(0, 5000] kg/m^3",
        )?;
        let n = &self.nip;
        check(
            !n.radius.is_empty()
                && n.radius.len() == n.stiffness.len()
                && n.radius.len() == n.damping.len(),
            "nip.radius",
            n.radius.len() as f64,
            "a non-empty table as long as nip.stiffness and nip.damping",
        )?;
        for pair in n.radius.windows(2) {
            check(
                pair[1] > pair[0],
                "nip.radius",
                pair[1],
                "strictly increasing",
            )?;
        }
        for &k in &n.stiffness {
            positive("nip.stiffness", k)?;
        }
        for &b in &n.damping {
            non_negative("nip.damping", b)?;
        }
        let p = &self.plant;
        positive("plant.mill_roll_mass", p.mill_roll_mass)?;
        positive("plant.contact_roll_mass", p.contact_roll_mass)?;
        positive("plant.slider_mass", p.slider_mass)?;
        positive("plant.frame_mass", p.frame_mass)?;
        positive("plant.mill_roll_stiffness", p.mill_roll_stiffness)?;
        positive("plant.slider_stiffness", p.slider_stiffness)?;
        positive("plant.frame_stiffness", p.frame_stiffness)?;
        non_negative("plant.mill_roll_damping", p.mill_roll_damping)?;
        non_negative("plant.slider_damping", p.slider_damping)?;
        non_negative("plant.frame_damping", p.frame_damping)?;
        positive("plant.contact_roll_radius", p.contact_roll_radius)?;
        let d = &self.drive;
        check(
            (1..=2).contains(&d.count),
            "drive.count",
            d.count as f64,
            "{1, 2}",
        )?;
        non_negative("drive.damping_constant", d.damping_constant)?;
        check(
            d.force_set.is_finite(),
            "drive.force_set",
            d.force_set,
            "finite",
        )?;
        check(
            d.force_ramp > 0.0,
            "drive.force_ramp",
            d.force_ramp,
            "(0, inf]",
        )?;
        non_negative("drive.integral_time", d.integral_time)?;
        non_negative("drive.encoder_resolution", d.encoder_resolution)?;
        non_negative(
            "drive.speed_filter_time_constant",
            d.speed_filter_time_constant,
        )?;
        non_negative(
            "drive.suppression_time_constant",
            d.suppression_time_constant,
        )?;
        check(
            d.peak_force > 0.0,
            "drive.peak_force",
            d.peak_force,
            "(0, inf]",
        )?;
        check(
            d.continuous_force > 0.0,
            "drive.continuous_force",
            d.continuous_force,
            "(0, inf]",
        )?;
        check(
            d.thermal_time_constant > 0.0,
            "drive.thermal_time_constant",
            d.thermal_time_constant,
            "(0, inf]",
        )?;
        check(
            d.standstill_derating > 0.0 && d.standstill_derating <= 1.0,
            "drive.standstill_derating",
            d.standstill_derating,
            "(0, 1]",
        )?;
        non_negative("drive.standstill_speed", d.standstill_speed)?;
        check(
            d.velocity_limit > 0.0,
            "drive.velocity_limit",
            d.velocity_limit,
            "(0, inf]",
        )?;
        check(
            d.current_loop_bandwidth > 0.0,
            "drive.current_loop_bandwidth",
            d.current_loop_bandwidth,
            "(0, inf] Hz",
        )?;
        check(
            (0.0..1.0).contains(&d.force_ripple),
            "drive.force_ripple",
            d.force_ripple,
            "[0, 1)",
        )?;
        positive("drive.ripple_period", d.ripple_period)?;
        crate::drive::validate(d)?;
        for (i, e) in self.schedule.iter().enumerate() {
            check(
                e.time.is_finite(),
                &format!("schedule[{i}].time"),
                e.time,
                "finite",
            )?;
            if let Some(b) = e.damping_constant {
                non_negative(&format!("schedule[{i}].damping_constant"), b)?;
            }
            if let Some(f) = e.force_set {
                check(
                    f.is_finite(),
                    &format!("schedule[{i}].force_set"),
                    f,
                    "finite",
                )?;
            }
        }
        for (i, e) in self.excitation.iter().enumerate() {
            e.validate(i)?;
        }
        Ok(())
    }
}

impl ExcitationConfig {
    fn validate(&self, i: usize) -> Result<(), CoreError> {
        let f = |name: &str| format!("excitation[{i}].{name}");
        match self {
            ExcitationConfig::Sine {
                amplitude,
                frequency,
                fade_in,
                ..
            } => {
                check(amplitude.is_finite(), &f("amplitude"), *amplitude, "finite")?;
                positive(&f("frequency"), *frequency)?;
                check(
                    fade_in.is_finite() && *fade_in >= 0.0,
                    &f("fade_in"),
                    *fade_in,
                    "finite and >= 0",
                )?;
            }
            ExcitationConfig::Triangle {
                amplitude,
                frequency,
                ..
            }
            | ExcitationConfig::Rectangle {
                amplitude,
                frequency,
                ..
            } => {
                check(amplitude.is_finite(), &f("amplitude"), *amplitude, "finite")?;
                positive(&f("frequency"), *frequency)?;
            }
            ExcitationConfig::Sweep {
                amplitude,
                f_start,
                f_stop,
                start,
                stop,
                ..
            } => {
                check(amplitude.is_finite(), &f("amplitude"), *amplitude, "finite")?;
                positive(&f("f_start"), *f_start)?;
                positive(&f("f_stop"), *f_stop)?;
                check(
                    stop.is_finite() && stop > start,
                    &f("stop"),
                    *stop,
                    "finite and after start",
                )?;
            }
            ExcitationConfig::Multisine {
                frequencies,
                amplitudes,
                phases,
                ..
            } => {
                check(
                    frequencies.len() == amplitudes.len()
                        && (phases.is_empty() || phases.len() == frequencies.len()),
                    &f("amplitudes"),
                    amplitudes.len() as f64,
                    "one per frequency",
                )?;
                for &fr in frequencies {
                    positive(&f("frequencies"), fr)?;
                }
            }
            ExcitationConfig::Noise {
                amplitude, band, ..
            } => {
                non_negative(&f("amplitude"), *amplitude)?;
                check(
                    band[0] > 0.0 && band[1] > band[0],
                    &f("band"),
                    band[0],
                    "0 < low < high",
                )?;
            }
            ExcitationConfig::Step { amplitude, .. } => {
                check(amplitude.is_finite(), &f("amplitude"), *amplitude, "finite")?;
            }
            ExcitationConfig::Impulse {
                impulse, duration, ..
            } => {
                check(impulse.is_finite(), &f("impulse"), *impulse, "finite")?;
                if let Some(d) = duration {
                    positive(&f("duration"), *d)?;
                }
            }
            ExcitationConfig::FilmStack {
                height, arc_length, ..
            } => {
                non_negative(&f("height"), *height)?;
                positive(&f("arc_length"), *arc_length)?;
            }
            ExcitationConfig::Runout {
                amplitude,
                harmonic,
                ..
            } => {
                check(amplitude.is_finite(), &f("amplitude"), *amplitude, "finite")?;
                positive(&f("harmonic"), *harmonic)?;
            }
            ExcitationConfig::Unbalance {
                target,
                unbalance,
                phase,
                ..
            } => {
                let other = match target {
                    Target::MillRoll | Target::ContactRoll => None,
                    Target::Slider => Some("slider"),
                    Target::Frame => Some("frame"),
                    Target::Surface => Some("surface"),
                };
                if let Some(name) = other {
                    return Err(CoreError::Config(format!(
                        "{}: {name} is not one of mill_roll, contact_roll (the roll the \
                         unbalance sits on)",
                        f("target")
                    )));
                }
                non_negative(&f("unbalance"), *unbalance)?;
                check(phase.is_finite(), &f("phase"), *phase, "finite")?;
            }
        }
        Ok(())
    }
}
