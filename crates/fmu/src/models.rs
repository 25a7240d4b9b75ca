//! The three models behind the FMUs, each built from a core config: one drive's state
//! machine around its controller, the plant alone (`contactroll_dynamics::cosim::PlantCosim`)
//! and the whole winder (the native `Simulation`). Each reads and writes its signals by name
//! and steps a whole number of controller samples; all are clonable (FMU state). Commands
//! come as one Boolean input each: a rising edge issues the command before the next sample.

use contactroll_control::{
    CommandRefused, DriveCommand, DriveOutputs, DriveStateMachine, StateMachineInputs,
    StateMachineOutputs,
};
use contactroll_dynamics::cosim::{without_recording, PlantCosim, PlantOutputs};
use contactroll_dynamics::denormals::FlushToZero;
use contactroll_dynamics::lumped::{XP, XS};
use contactroll_dynamics::operation::{state_machine_params, InitialState};
use contactroll_dynamics::simulation::{drive_params, BOUNCE_TOLERANCE};
use contactroll_dynamics::winding::Winding;
use contactroll_dynamics::{Config, CoreError, Simulation};

use crate::variables::{command_of, Kind, Signal};

/// A value of a signal: every FMI type this FMU uses, held as f64 (booleans 0/1, integers
/// exactly representable).
pub type Value = f64;

/// The last value of each command input (a rising edge issues the command) and the commands
/// refused so far.
#[derive(Clone, Default)]
pub struct Commands {
    held: Vec<(Signal, bool)>,
    pub refused: u64,
}

impl Commands {
    fn get(&self, s: Signal) -> bool {
        self.held.iter().any(|&(h, on)| h == s && on)
    }

    /// The command to issue when input `s` is set to `on`: on a rising edge only.
    fn edge(&mut self, s: Signal, on: bool) -> Option<DriveCommand> {
        let was = self.get(s);
        self.held.retain(|&(h, _)| h != s);
        self.held.push((s, on));
        (on && !was).then(|| command_of(s)).flatten()
    }
}

/// A refused command, for the log.
pub fn refused_message(r: CommandRefused) -> String {
    format!(
        "command {:?} refused in state {:?} (nothing changed; in Fault only Acknowledge and \
         Disable are taken)",
        r.command, r.state
    )
}

/// One drive's state machine with its held inputs and its last outputs.
#[derive(Clone)]
pub struct ControllerModel {
    /// As built from the parameters, before the start (`restart` starts from it again).
    fresh: DriveStateMachine,
    pub machine: DriveStateMachine,
    initial_state: InitialState,
    /// dR_W/dt at the start (m/s): the continuous speed the controller starts with.
    retreat: f64,
    pub inputs: StateMachineInputs,
    pub outputs: StateMachineOutputs,
    commands: Commands,
}

impl ControllerModel {
    /// The state machine of the scenario's drives, started as `Simulation::new` starts them
    /// (`operation.initial_state`): pressing in the steady state at the plant's initial
    /// encoder position, moving with the retreat of the growing roll, with the initial set
    /// point of each drive; or at standstill at the park position; or disabled.
    fn new(c: &Config) -> Result<Self, CoreError> {
        // The plant as `Simulation::new` builds it, which refuses a bad drive or operation
        // parameter with the core's message first.
        let plant = PlantCosim::new(c)?;
        let fresh = DriveStateMachine::new(drive_params(c), state_machine_params(c))
            .map_err(|e| CoreError::Config(format!("drive state machine: code {}", e.code())))?;
        let share = 1.0 / c.drive.count as f64;
        let inputs = StateMachineInputs {
            drive: contactroll_control::DriveInputs {
                position: plant.state[XS] - plant.state[XP],
                force_set: c.drive.force_set * share,
                damping_constant: c.drive.damping_constant * share,
                damping_enabled: c.drive.damping_enabled as u8,
            },
            set_point_alive: 1,
        };
        let retreat = Winding::new(&c.winding, c.time.start).radius_rate(c.time.start);
        let mut model = ControllerModel {
            fresh,
            machine: fresh,
            initial_state: c.operation.initial_state,
            retreat,
            inputs,
            outputs: StateMachineOutputs::default(),
            commands: Commands::default(),
        };
        model.start();
        model.outputs.drive.force_command = plant.force_command;
        Ok(model)
    }

    /// The state machine from its fresh state, started in the initial state at the inputs.
    fn start(&mut self) {
        let i = self.inputs.drive;
        self.machine = self.fresh;
        match self.initial_state {
            InitialState::Pressing => self.machine.start_pressing(
                i.position,
                self.retreat,
                i.force_set,
                i.damping_constant,
            ),
            InitialState::Standstill => self.machine.start_standstill(i.position),
            InitialState::Disabled => {}
        }
        let m = &self.machine;
        self.outputs = StateMachineOutputs {
            drive: DriveOutputs {
                force_set_ramped: if m.state() == contactroll_control::DriveState::Pressing {
                    i.force_set
                } else {
                    0.0
                },
                speed_act: if m.state() == contactroll_control::DriveState::Pressing {
                    self.retreat
                } else {
                    0.0
                },
                ..DriveOutputs::default()
            },
            position_ref: i.position,
            state: m.state() as u8,
            fault: m.fault() as u8,
            reaction: m.reaction() as u8,
            ..StateMachineOutputs::default()
        };
    }
}

/// The whole winder with its command inputs.
#[derive(Clone)]
pub struct WinderModel {
    pub sim: Simulation,
    commands: Commands,
}

#[derive(Clone)]
pub enum Model {
    Controller(Box<ControllerModel>),
    Plant(Box<PlantCosim>),
    Winder(Box<WinderModel>),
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

/// The state machine's own outputs (state, fault, reaction, reference).
fn machine_output(
    state: u8,
    fault: u8,
    reaction: u8,
    position_ref: f64,
    s: Signal,
) -> Option<Value> {
    use Signal::*;
    Some(match s {
        DriveState => f64::from(state),
        DriveFault => f64::from(fault),
        DriveReaction => f64::from(reaction),
        PositionRef => position_ref,
        _ => return None,
    })
}

impl Model {
    /// The model of `kind` for the core config `c` (validated by the core).
    pub fn new(kind: Kind, c: &Config) -> Result<Model, CoreError> {
        Ok(match kind {
            Kind::Controller => Model::Controller(Box::new(ControllerModel::new(c)?)),
            Kind::Plant => Model::Plant(Box::new(PlantCosim::new(c)?)),
            Kind::Winder => Model::Winder(Box::new(WinderModel {
                sim: Simulation::new(&without_recording(c))?,
                commands: Commands::default(),
            })),
        })
    }

    /// Start again from the inputs set during initialisation: the state machine in its
    /// initial state at the position and set point given (the plant and winder start from
    /// theirs). Commands set during initialisation act from the first step.
    pub fn restart(&mut self) {
        if let Model::Controller(c) = self {
            let force_command = c.outputs.drive.force_command;
            c.start();
            c.outputs.drive.force_command = force_command;
        }
    }

    /// Time (s) of the model.
    pub fn time(&self, start: f64, sample_time: f64, samples: u64) -> f64 {
        match self {
            Model::Controller(_) => start + samples as f64 * sample_time,
            Model::Plant(p) => p.t,
            Model::Winder(w) => w.sim.t,
        }
    }

    /// The value of signal `s` at the current communication point (None: not a signal of
    /// this model).
    pub fn get(&self, s: Signal) -> Option<Value> {
        use Signal::*;
        match self {
            Model::Controller(c) => {
                let (i, o) = (&c.inputs, &c.outputs);
                match s {
                    Position => Some(i.drive.position),
                    ForceSet => Some(i.drive.force_set),
                    DampingConstant => Some(i.drive.damping_constant),
                    DampingEnabled => Some(flag(i.drive.damping_enabled != 0)),
                    SetPointAlive => Some(flag(i.set_point_alive != 0)),
                    CommandsRefused => Some(c.commands.refused as f64),
                    _ if command_of(s).is_some() => Some(flag(c.commands.get(s))),
                    _ => controller_output(&o.drive, s).or_else(|| {
                        machine_output(o.state, o.fault, o.reaction, o.position_ref, s)
                    }),
                }
            }
            Model::Plant(p) => match s {
                ForceCommand => Some(p.force_command),
                ExcitationForce => Some(p.excitation_force),
                LiftOffs => Some(p.lift_offs as f64),
                _ => plant_output(&p.outputs(), s),
            },
            Model::Winder(w) => match (&w.sim, s) {
                (sim, ForceSet) => Some(sim.set_points.force_set),
                (sim, DampingConstant) => Some(sim.set_points.damping_constant),
                (sim, DampingEnabled) => Some(flag(sim.set_points.damping_enabled)),
                (sim, LiftOffs) => Some(sim.events.len() as f64),
                (sim, CommandsRefused) => {
                    Some((w.commands.refused + sim.stats.commands_refused) as f64)
                }
                (_, s) if command_of(s).is_some() => Some(flag(w.commands.get(s))),
                (
                    sim,
                    ForceCommand | SpeedAct | DiffSpeed | DampingForce | ForceSetRamped | Limited
                    | DriveError | ErrorCode,
                ) => controller_output(&sim.last_outputs[0], s),
                (sim, DriveState | DriveFault | DriveReaction) => {
                    let m = sim.machine(0);
                    machine_output(m.state() as u8, m.fault() as u8, m.reaction() as u8, 0.0, s)
                }
                (sim, _) => plant_output(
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
    /// points act from the next sample on, until the scenario's schedule changes them. A
    /// command input's rising edge issues its command; a refused one is counted and its
    /// message returned (for the log), nothing else changes.
    pub fn set(&mut self, s: Signal, v: Value) -> Option<String> {
        use Signal::*;
        let refused = match (self, s) {
            (Model::Controller(c), _) if command_of(s).is_some() => {
                let m = &mut c.machine;
                let answer = c.commands.edge(s, v != 0.0).map(|cmd| m.command(cmd));
                (answer, &mut c.commands.refused)
            }
            (Model::Winder(w), _) if command_of(s).is_some() => {
                let sim = &mut w.sim;
                let answer = w.commands.edge(s, v != 0.0).map(|cmd| sim.command(cmd));
                (answer, &mut w.commands.refused)
            }
            (Model::Controller(c), _) => {
                let i = &mut c.inputs;
                match s {
                    Position => i.drive.position = v,
                    ForceSet => i.drive.force_set = v,
                    DampingConstant => i.drive.damping_constant = v,
                    DampingEnabled => i.drive.damping_enabled = (v != 0.0) as u8,
                    SetPointAlive => i.set_point_alive = (v != 0.0) as u8,
                    _ => {}
                }
                return None;
            }
            (Model::Plant(p), ForceCommand) => {
                p.force_command = v;
                return None;
            }
            (Model::Plant(p), ExcitationForce) => {
                p.excitation_force = v;
                return None;
            }
            (Model::Winder(w), _) => {
                let sp = &mut w.sim.set_points;
                match s {
                    ForceSet => sp.force_set = v,
                    DampingConstant => sp.damping_constant = v,
                    DampingEnabled => sp.damping_enabled = v != 0.0,
                    _ => {}
                }
                return None;
            }
            _ => return None,
        };
        match refused {
            (Some(Err(r)), count) => {
                *count += 1;
                Some(refused_message(r))
            }
            _ => None,
        }
    }

    /// Step `samples` controller samples (the controller: its one sample, inputs sampled at
    /// the start of the step, outputs the response).
    pub fn step(&mut self, samples: u64) -> Result<(), CoreError> {
        match self {
            Model::Controller(c) => {
                let _ftz = FlushToZero::enable();
                for _ in 0..samples {
                    c.outputs = c.machine.step(&c.inputs);
                }
                Ok(())
            }
            Model::Plant(p) => p.step(samples),
            Model::Winder(w) => w.sim.step(samples),
        }
    }
}
