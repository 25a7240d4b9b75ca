//! Co-simulation front ends of the one stepping kernel (DESIGN §3), for an FMU's `doStep`:
//! the plant alone with the drives' force command as an input (`PlantCosim`), the outputs a
//! co-simulation reads at a communication point (`PlantOutputs`), and communication steps of
//! any whole number of controller samples (`samples_in_step`).
//!
//! `PlantCosim` steps the plant over one sample exactly as `Simulation::step_sample` does
//! (the exact in-contact stepper, else RK4 substeps with the nip's crossings located), with
//! the command held over the sample: fed the commands the `Simulation`'s controllers compute,
//! it reproduces the native run bit for bit.

use crate::config::Config;
use crate::contact::nip_force;
use crate::denormals::FlushToZero;
use crate::error::CoreError;
use crate::exact::ExactStepper;
use crate::lumped::{
    ExcitationValues, Lumped, State, F1, N_STATE, VCW, VP, VS, VW, XCW, XP, XS, XW,
};
use crate::simulation::{describe_state, within_bounds, Simulation, BOUNCE_TOLERANCE};
use crate::stepper::{step_located, substep_spans, Crossings, System};

/// Relative tolerance (of one sample) within which a communication step counts as a whole
/// number of samples: an importer summing float step sizes over hours stays far inside it.
pub const STEP_SNAP: f64 = 1e-6;

/// The number of controller samples of `sample_time` (s) in a communication step of `h` (s),
/// or an error naming the step when it is not a positive whole number of samples.
pub fn samples_in_step(h: f64, sample_time: f64) -> Result<u64, CoreError> {
    let n = (h / sample_time).round();
    if h.is_finite() && n >= 1.0 && (h / sample_time - n).abs() <= STEP_SNAP {
        Ok(n as u64)
    } else {
        Err(CoreError::Config(format!(
            "communication step size: {h} s is not a whole number of controller samples of \
             {sample_time} s (allowed: n·{sample_time} s, n = 1, 2, ...)"
        )))
    }
}

/// A copy of `c` that records only its first sample: a co-simulation reads the outputs at its
/// communication points, and hours of stepping must not grow a recording.
pub fn without_recording(c: &Config) -> Config {
    let mut c = c.clone();
    c.record.windows = vec![[c.time.start, c.time.start]];
    c
}

/// What a co-simulation reads from the plant at a communication point: the columns of
/// `timeseries.parquet` of the same name (displacements dynamic, from the initial state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantOutputs {
    /// Encoder position x_act = x_s − x_p (m), absolute: what the drive controller reads.
    pub x_act: f64,
    pub x_w: f64,
    pub x_cw: f64,
    pub x_s: f64,
    pub x_p: f64,
    pub v_w: f64,
    pub v_cw: f64,
    pub v_s: f64,
    pub v_p: f64,
    /// Penetration (m), > 0 pressing.
    pub delta: f64,
    /// Nip force (N).
    pub f_nip: f64,
    /// Total motor force on the slider (N).
    pub f_mot: f64,
    /// Wound-roll radius R_W (m).
    pub radius: f64,
}

impl PlantOutputs {
    /// The outputs of `plant` in state `y` at the instant `t` of sample `sample` (`y0`: the
    /// initial state): the recorded row of that sample, bit for bit. The winding's refresh at
    /// the sample (radius, nip stiffness) acts on a copy: the plant's own refresh stays with
    /// the next step (an excitation's noise draws once per sample).
    pub fn at_sample(plant: &Lumped, t: f64, sample: u64, y: &State, y0: &State) -> Self {
        let mut plant = plant.clone();
        plant.on_sample(t, sample);
        let e = plant.input(t);
        let (delta, rate) = plant.penetration(t, y, &e);
        PlantOutputs {
            x_act: y[XS] - y[XP],
            x_w: y[XW] - y0[XW],
            x_cw: y[XCW] - y0[XCW],
            x_s: y[XS] - y0[XS],
            x_p: y[XP] - y0[XP],
            v_w: y[VW],
            v_cw: y[VCW],
            v_s: y[VS],
            v_p: y[VP],
            delta,
            f_nip: nip_force(delta, rate, plant.k_cw, plant.b_cw),
            f_mot: plant.motor_force(y),
            radius: plant.winding.radius(t),
        }
    }
}

/// The plant with an external force on the contact roll added to its excitations (N).
struct Pushed<'a> {
    plant: &'a Lumped,
    force: f64,
}

impl System<{ crate::lumped::N_STATE }> for Pushed<'_> {
    type Input = ExcitationValues;

    fn input(&self, t: f64) -> ExcitationValues {
        let mut e = self.plant.input(t);
        e.force[1] += self.force; // force[1]: on the contact roll
        e
    }

    fn rhs(&self, t: f64, y: &State, u: &ExcitationValues) -> State {
        self.plant.rhs(t, y, u)
    }

    fn event(&self, t: f64, y: &State, u: &ExcitationValues) -> f64 {
        self.plant.event(t, y, u)
    }

    fn event_rate(&self, t: f64, y: &State, u: &ExcitationValues) -> f64 {
        self.plant.event_rate(t, y, u)
    }

    fn event_change(
        &self,
        from: (f64, &State, &ExcitationValues),
        to: (f64, &State, &State, &ExcitationValues),
    ) -> f64 {
        self.plant.event_change(from, to)
    }
}

/// The lumped plant alone, stepped sample by sample with the drives' force command and an
/// external excitation force held over each communication step. Clonable (FMU state).
#[derive(Clone)]
pub struct PlantCosim {
    pub plant: Lumped,
    pub state: State,
    /// The initial state (static equilibrium under the initial set point, or 0).
    pub equilibrium_state: State,
    pub t: f64,
    pub sample: u64,
    sample_time: f64,
    substeps: usize,
    drive_count: usize,
    /// Force command of each drive (N), held: the input of the current loop.
    pub force_command: f64,
    /// External force on the contact roll (N, +z away from the mill roll), added to the
    /// scenario's excitations; the exact stepper steps only while it is 0.
    pub excitation_force: f64,
    /// Passages of delta below −`BOUNCE_TOLERANCE` (lift-offs) located so far.
    pub lift_offs: u64,
    delta: f64,
    crossings: Crossings,
    exact: ExactStepper,
}

impl PlantCosim {
    /// The plant of `c`, in the initial state `Simulation::new` gives it (the same checks), the
    /// force command that of the initial state (the initial set point per drive).
    pub fn new(c: &Config) -> Result<Self, CoreError> {
        let sim = Simulation::new(&without_recording(c))?;
        let state = sim.state;
        let plant = sim.plant;
        let delta = plant.event(plant.t0, &state, &plant.input(plant.t0));
        Ok(PlantCosim {
            force_command: plant.force_command[0],
            equilibrium_state: state,
            state,
            t: sim.t,
            sample: 0,
            sample_time: c.time.sample_time,
            substeps: c.time.substeps,
            drive_count: c.drive.count,
            excitation_force: 0.0,
            lift_offs: 0,
            delta,
            crossings: Crossings::through(-BOUNCE_TOLERANCE),
            exact: sim.exact,
            plant,
        })
    }

    /// Step `samples` controller samples with the inputs held.
    pub fn step(&mut self, samples: u64) -> Result<(), CoreError> {
        let _ftz = FlushToZero::enable();
        for _ in 0..samples {
            self.step_sample()?;
        }
        Ok(())
    }

    /// The outputs at the current time.
    pub fn outputs(&self) -> PlantOutputs {
        PlantOutputs::at_sample(
            &self.plant,
            self.t,
            self.sample,
            &self.state,
            &self.equilibrium_state,
        )
    }

    /// One sample: refresh, hold the command, integrate (as `Simulation::step_sample`).
    fn step_sample(&mut self) -> Result<(), CoreError> {
        self.plant.on_sample(self.t, self.sample);
        for i in 0..self.drive_count {
            self.plant.force_command[i] = self.force_command;
            if self.plant.ideal_current_loop() {
                self.state[F1 + i] = self.force_command;
            }
        }
        let (t_start, before) = (self.t, self.state);
        let t_next = self.plant.t0 + (self.sample + 1) as f64 * self.sample_time;
        let exact = self.excitation_force == 0.0
            && self
                .exact
                .step(&self.plant, t_start, t_next, &mut self.state);
        if exact {
            self.delta = self
                .plant
                .event(t_next, &self.state, &self.plant.input(t_next));
        } else {
            let sys = Pushed {
                plant: &self.plant,
                force: self.excitation_force,
            };
            let h = self.sample_time / self.substeps as f64;
            let mut u = sys.input(t_start);
            for (t, t_end) in substep_spans(t_start, t_next, h, self.substeps) {
                let (y, g, u1) = step_located(
                    &sys,
                    t,
                    &self.state,
                    self.delta,
                    &u,
                    t_end,
                    &mut self.crossings,
                );
                self.lift_offs += self.crossings.iter().filter(|c| !c.rising).count() as u64;
                (self.state, self.delta, u) = (y, g, u1);
            }
        }
        self.sample += 1;
        self.t = self.plant.t0 + self.sample as f64 * self.sample_time;
        if !within_bounds::<N_STATE>(&self.state) {
            return Err(CoreError::NonFinite {
                time: t_start,
                state: describe_state(&before, &[]),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recorder::COLUMNS;

    /// The paper-like winder of `simulation::tests`, a 2 kN sine on the contact roll.
    fn config() -> Config {
        Config::from_json(
            r#"{
            "time": {"start": 10.0, "end": 10.3, "sample_time": 125e-6, "substeps": 2},
            "winding": {"frozen": false, "core_radius": 0.15, "film_thickness": 14.8e-6,
                         "speed": 8.33, "width": 10.0, "film_density": 1390.0},
            "nip": {"radius": [0.15, 0.8], "stiffness": [8e6, 8.4e6], "damping": [5e3, 5.3e3]},
            "plant": {"mill_roll_mass": 8000.0, "contact_roll_mass": 1200.0,
                       "slider_mass": 600.0, "frame_mass": 4000.0,
                       "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 2e4,
                       "slider_stiffness": 5e8, "slider_damping": 4e4,
                       "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                       "contact_roll_radius": 0.15},
            "drive": {"force_set": 3000.0, "damping_constant": 5000.0, "count": 2,
                      "encoder_resolution": 1e-6, "computation_delay": true,
                      "current_loop_bandwidth": 1000.0},
            "excitation": [{"kind": "sine", "target": "contact_roll", "amplitude": 6000.0,
                            "frequency": 10.0}]
        }"#,
        )
        .unwrap()
    }

    fn column(sim: &Simulation, name: &str) -> Vec<f64> {
        let i = COLUMNS.iter().position(|c| *c == name).unwrap();
        sim.recorder.data[i].clone()
    }

    #[test]
    fn plant_fed_the_native_commands_reproduces_the_native_run_bit_for_bit() {
        // 6 kN at 10 Hz lifts the contact roll off: the RK4 path with located crossings runs
        // as well as the exact one.
        let c = config();
        let mut native = Simulation::new(&c).unwrap();
        let mut plant = PlantCosim::new(&c).unwrap();
        let mut commands = Vec::new();
        while native.sample < native.n_samples {
            native.step_sample().unwrap();
            commands.push(native.last_outputs[0].force_command);
        }
        native.finish();
        assert!(!native.events.is_empty(), "the nip opens");
        let (t, delta, f_nip) = (
            column(&native, "t"),
            column(&native, "delta"),
            column(&native, "f_nip"),
        );
        for (k, &cmd) in commands.iter().enumerate() {
            let out = plant.outputs();
            assert_eq!(plant.t, t[k], "time at sample {k}");
            assert_eq!((out.delta, out.f_nip), (delta[k], f_nip[k]), "sample {k}");
            plant.force_command = cmd;
            plant.step(1).unwrap();
        }
        assert_eq!(plant.state, native.state, "the end state, bit for bit");
        assert_eq!(plant.lift_offs as usize, native.events.len());
    }

    #[test]
    fn an_external_force_on_the_contact_roll_acts_like_the_same_excitation() {
        // A constant 500 N on the contact roll through the input, against the same force as
        // a step excitation of the scenario (the exact stepper off in both: RK4 alike).
        let mut c = config();
        c.excitation.clear();
        c.time.stepper = "rk4".into();
        let mut pushed = PlantCosim::new(&c).unwrap();
        pushed.excitation_force = 500.0;
        let mut with_step = c.clone();
        with_step.excitation = serde_json::from_str(
            r#"[{"kind": "step", "target": "contact_roll", "amplitude": 500.0, "start": 0.0}]"#,
        )
        .unwrap();
        let mut stepped = PlantCosim::new(&with_step).unwrap();
        pushed.step(400).unwrap();
        stepped.step(400).unwrap();
        let (a, b) = (pushed.outputs(), stepped.outputs());
        assert!(
            a.x_cw > 1e-6,
            "the force moves the contact roll: {}",
            a.x_cw
        );
        assert!(
            (a.x_cw - b.x_cw).abs() <= 1e-12 * a.x_cw.abs(),
            "{a:?} vs {b:?}"
        );
    }

    #[test]
    fn a_step_of_a_fraction_of_a_sample_is_refused_naming_the_step() {
        assert_eq!(samples_in_step(125e-6 * 8.0, 125e-6).unwrap(), 8);
        assert_eq!(samples_in_step(1e-3 + 1e-15, 125e-6).unwrap(), 8);
        for h in [0.0, -125e-6, 60e-6, 190e-6, f64::NAN] {
            let e = samples_in_step(h, 125e-6).unwrap_err().to_string();
            assert!(e.contains("communication step size"), "{e}");
        }
    }
}
