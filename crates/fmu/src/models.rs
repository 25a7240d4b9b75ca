//! The three models behind the FMUs, each built from a core config: one drive's controller,
//! the plant alone (`contactroll_dynamics::cosim::PlantCosim`) and the whole winder (the
//! native `Simulation`). Each reads and writes its signals by name and steps a whole number
//! of controller samples; all are clonable (FMU state).

use contactroll_control::{DriveController, DriveInputs, DriveOutputs, DriveParams};
use contactroll_dynamics::cosim::{without_recording, PlantCosim, PlantOutputs};
use contactroll_dynamics::denormals::FlushToZero;
use contactroll_dynamics::lumped::{XP, XS};
use contactroll_dynamics::simulation::{drive_params, BOUNCE_TOLERANCE};
use contactroll_dynamics::winding::Winding;
use contactroll_dynamics::{Config, CoreError, Simulation};

use crate::variables::{Kind, Signal};

/// A value of a signal: every FMI type this FMU uses, held as f64 (booleans 0/1, integers
/// exactly representable).
pub type Value = f64;

/// One drive's controller with its held inputs and its last outputs.
#[derive(Clone)]
pub struct ControllerModel {
    pub drive: DriveController,
    /// dR_W/dt at the start (m/s): the continuous speed the controller starts with.
    retreat: f64,
    pub inputs: DriveInputs,
    pub outputs: DriveOutputs,
    /// The last value of the `acknowledge` input (its rising edge acknowledges).
    acknowledge: bool,
}

impl ControllerModel {
    /// The controller of the scenario's drives, in the steady state `Simulation::new` starts
    /// them in: at the plant's initial encoder position, moving with the retreat of the
    /// growing roll, pressing with the initial set point of each drive.
    fn new(c: &Config) -> Result<Self, CoreError> {
        // The plant as `Simulation::new` builds it, which refuses a bad drive parameter with
        // the core's message first.
        let plant = PlantCosim::new(c)?;
        let share = 1.0 / c.drive.count as f64;
        // The controller alone ramps the set point itself (in the simulation the state
        // machine does, with the same arithmetic at equal rise and fall rates).
        let params = DriveParams {
            force_ramp: c.drive.force_ramp * share,
            ..drive_params(c)
        };
        let mut drive =
            DriveController::new(params).map_err(|e| CoreError::Config(e.to_string()))?;
        let inputs = DriveInputs {
            position: plant.state[XS] - plant.state[XP],
            force_set: c.drive.force_set * share,
            damping_constant: c.drive.damping_constant * share,
            damping_enabled: c.drive.damping_enabled as u8,
        };
        let retreat = Winding::new(&c.winding, c.time.start).radius_rate(c.time.start);
        drive.reset(inputs.position, retreat, inputs.force_set);
        let outputs = DriveOutputs {
            force_command: plant.force_command,
            force_set_ramped: inputs.force_set,
            speed_act: retreat,
            ..DriveOutputs::default()
        };
        Ok(ControllerModel {
            drive,
            retreat,
            inputs,
            outputs,
            acknowledge: false,
        })
    }
}

#[derive(Clone)]
pub enum Model {
    Controller(Box<ControllerModel>),
    Plant(Box<PlantCosim>),
    Winder(Box<Simulation>),
}

fn flag(b: bool) -> Value {
    if b {
        1.0
    } else {
        0.0
    }
}

fn plant_output(o: &PlantOutputs, s: Signal) -> Option<Value> {
    use Signal::*;
    Some(match s {
        XAct => o.x_act,
        XW => o.x_w,
        XCw => o.x_cw,
        XS => o.x_s,
        XP => o.x_p,
        VW => o.v_w,
        VCw => o.v_cw,
        VS => o.v_s,
        VP => o.v_p,
        Delta => o.delta,
        FNip => o.f_nip,
        FMot => o.f_mot,
        Radius => o.radius,
        Bouncing => flag(o.delta < -BOUNCE_TOLERANCE),
        _ => return None,
    })
}

fn controller_output(o: &DriveOutputs, s: Signal) -> Option<Value> {
    use Signal::*;
    Some(match s {
        ForceCommand => o.force_command,
        SpeedAct => o.speed_act,
        DiffSpeed => o.diff_speed,
        DampingForce => o.damping_force,
        ForceSetRamped => o.force_set_ramped,
        Limited => flag(o.limited != 0),
        DriveError => flag(o.error != 0),
        ErrorCode => f64::from(o.error_code),
        _ => return None,
    })
}

impl Model {
    /// The model of `kind` for the core config `c` (validated by the core).
    pub fn new(kind: Kind, c: &Config) -> Result<Model, CoreError> {
        Ok(match kind {
            Kind::Controller => Model::Controller(Box::new(ControllerModel::new(c)?)),
            Kind::Plant => Model::Plant(Box::new(PlantCosim::new(c)?)),
            Kind::Winder => Model::Winder(Box::new(Simulation::new(&without_recording(c))?)),
        })
    }

    /// Start again from the inputs set during initialisation: the controller in its steady
    /// state at the position and set point given (the plant and winder start from theirs).
    pub fn restart(&mut self) {
        if let Model::Controller(c) = self {
            c.drive
                .reset(c.inputs.position, c.retreat, c.inputs.force_set);
            c.outputs.force_set_ramped = c.inputs.force_set;
        }
    }

    /// Time (s) of the model.
    pub fn time(&self, start: f64, sample_time: f64, samples: u64) -> f64 {
        match self {
            Model::Controller(_) => start + samples as f64 * sample_time,
            Model::Plant(p) => p.t,
            Model::Winder(s) => s.t,
        }
    }

    /// The value of signal `s` at the current communication point (None: not a signal of
    /// this model).
    pub fn get(&self, s: Signal) -> Option<Value> {
        use Signal::*;
        match self {
            Model::Controller(c) => match s {
                Position => Some(c.inputs.position),
                ForceSet => Some(c.inputs.force_set),
                DampingConstant => Some(c.inputs.damping_constant),
                DampingEnabled => Some(flag(c.inputs.damping_enabled != 0)),
                Acknowledge => Some(flag(c.acknowledge)),
                _ => controller_output(&c.outputs, s),
            },
            Model::Plant(p) => match s {
                ForceCommand => Some(p.force_command),
                ExcitationForce => Some(p.excitation_force),
                LiftOffs => Some(p.lift_offs as f64),
                _ => plant_output(&p.outputs(), s),
            },
            Model::Winder(sim) => match s {
                ForceSet => Some(sim.set_points.force_set),
                DampingConstant => Some(sim.set_points.damping_constant),
                DampingEnabled => Some(flag(sim.set_points.damping_enabled)),
                LiftOffs => Some(sim.events.len() as f64),
                ForceCommand | SpeedAct | DiffSpeed | DampingForce | ForceSetRamped | Limited
                | DriveError | ErrorCode => controller_output(&sim.last_outputs[0], s),
                _ => plant_output(
                    &PlantOutputs::at_sample(
                        &sim.plant,
                        sim.t,
                        sim.sample,
                        &sim.state,
                        &sim.equilibrium_state,
                    ),
                    s,
                ),
            },
        }
    }

    /// Set input `s` to `v` (checked by the caller: finite, booleans 0/1). The winder's set
    /// points act from the next sample on, until the scenario's schedule changes them.
    pub fn set(&mut self, s: Signal, v: Value) -> bool {
        use Signal::*;
        match (self, s) {
            (Model::Controller(c), Position) => c.inputs.position = v,
            (Model::Controller(c), ForceSet) => c.inputs.force_set = v,
            (Model::Controller(c), DampingConstant) => c.inputs.damping_constant = v,
            (Model::Controller(c), DampingEnabled) => c.inputs.damping_enabled = (v != 0.0) as u8,
            (Model::Controller(c), Acknowledge) => {
                // A rising edge acknowledges before the next sample, as an operator would.
                if v != 0.0 && !c.acknowledge {
                    c.drive.acknowledge();
                }
                c.acknowledge = v != 0.0;
            }
            (Model::Plant(p), ForceCommand) => p.force_command = v,
            (Model::Plant(p), ExcitationForce) => p.excitation_force = v,
            (Model::Winder(sim), ForceSet) => sim.set_points.force_set = v,
            (Model::Winder(sim), DampingConstant) => sim.set_points.damping_constant = v,
            (Model::Winder(sim), DampingEnabled) => sim.set_points.damping_enabled = v != 0.0,
            _ => return false,
        }
        true
    }

    /// Step `samples` controller samples (the controller: its one sample, inputs sampled at
    /// the start of the step, outputs the response).
    pub fn step(&mut self, samples: u64) -> Result<(), CoreError> {
        match self {
            Model::Controller(c) => {
                let _ftz = FlushToZero::enable();
                for _ in 0..samples {
                    c.outputs = c.drive.step(&c.inputs);
                }
                Ok(())
            }
            Model::Plant(p) => p.step(samples),
            Model::Winder(sim) => {
                let _ftz = FlushToZero::enable();
                for _ in 0..samples {
                    sim.step_sample()?;
                }
                Ok(())
            }
        }
    }
}
