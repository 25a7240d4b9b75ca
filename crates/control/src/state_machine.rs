//! The drive's state machine around the force/damping controller: the paper's four functions
//! of the feeding drive (build the nip force, damp, move back with the growing roll, move to
//! the new mill roll) as states, with faults and their reactions (`docs/controller.md`).
//!
//! ```text
//! Disabled ─Enable─► Standstill ─Approach─► Approach ─contact─► Pressing ─Retract─► Retract
//!                        ▲  (position loop,        (position loop,   (DriveController:  (profile to
//!                        │   holds x)               jerk-limited      force + damping)   park)
//!                        │                          profile)              │                 │
//!                        └───────────────────────── at park ◄─────────────┼─────────────────┘
//!                                                      RollChange ◄───────┘ ─ at roll-change position,
//!                                                      after the dwell ─► Approach (new mill roll)
//! any fault ─► Fault (reaction: hold force | retract | torque off) ─Acknowledge─► see below
//! ```
//!
//! Pressing is today's `DriveController`, unchanged; the state machine rate-limits its set
//! points (separate rise and fall rates) and owns the position loop of the other modes:
//! `F = F_bias + K_p·(x_act − x_ref) + K_v·(speed_act − v_ref) − m_ff·a_ref` (positive presses
//! toward the mill roll, −z), limited to ±peak force. `F_bias` carries the pressing force into
//! a position mode and fades at `force_ramp_down`, and at contact the force controller starts
//! from the position loop's force: both switches are bumpless.
//!
//! The winding's sample (Pressing, nothing pending, no limit acting) takes a straight path with
//! the same bits (`step_pressing_steady`); everything else the general one (`step_general`).

use crate::profile::{rate_limited, Profile, ProfileLimits};
use crate::state_machine_params::{StateMachineParamError, StateMachineParams};
use crate::{within, DriveController, DriveInputs, DriveOutputs, DriveParams, ParamError};

// The join comparison of a split run (a child: it names every private field).
#[path = "join.rs"]
mod join;
pub use join::{relative_difference, JoinScales};

/// State of the drive (`StateMachineOutputs::state`, `CR_STATE_*`).
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DriveState {
    /// Torque off.
    #[default]
    Disabled = 0,
    /// Position loop holding the contact roll where it is (after Enable, or at park).
    Standstill = 1,
    /// Position loop on the approach profile toward the mill roll, until contact.
    Approach = 2,
    /// Force control: nip force + electronic damping, following the growing roll.
    Pressing = 3,
    /// Position loop on the profile back to the park position.
    Retract = 4,
    /// Position loop to the roll-change position, a dwell, then Approach (the new mill roll).
    RollChange = 5,
    /// A fault: its reaction runs until Acknowledge.
    Fault = 6,
}

/// A command of the line's control system (`CR_CMD_*`).
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveCommand {
    /// Disabled → Standstill (position loop on, holding).
    Enable = 1,
    /// Any state → Disabled (torque off; a fault stays latched until Acknowledge).
    Disable = 2,
    /// Standstill, Retract, RollChange → Approach.
    Approach = 3,
    /// Standstill, Approach, Pressing, RollChange → Retract.
    Retract = 4,
    /// Standstill, Approach, Pressing, Retract → RollChange.
    RollChange = 5,
    /// Clear the fault (and the controller's error state); accepted in every state.
    Acknowledge = 6,
}

impl DriveCommand {
    /// The command of a C code, if any.
    pub const fn from_code(code: u8) -> Option<Self> {
        use DriveCommand::*;
        match code {
            1 => Some(Enable),
            2 => Some(Disable),
            3 => Some(Approach),
            4 => Some(Retract),
            5 => Some(RollChange),
            6 => Some(Acknowledge),
            _ => None,
        }
    }
}

/// The first fault since the last Acknowledge (`StateMachineOutputs::fault`, `CR_FAULT_*`).
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fault {
    #[default]
    None = 0,
    /// The encoder changed by more than `encoder_jump_limit` in one sample.
    EncoderJump = 1,
    /// The encoder reading stood still for `encoder_frozen_time` while the profile moved.
    EncoderFrozen = 2,
    /// |x_act − x_ref| above `following_error_limit` in a position mode.
    FollowingError = 3,
    /// The force at its limit for longer than `force_limit_time` while pressing.
    ForceAtLimit = 4,
    /// diff_speed away from the mill roll above `bounce_speed` while pressing.
    Bouncing = 5,
    /// No set-point refresh (`set_point_alive`) for longer than `watchdog_time` while pressing.
    SetPointWatchdog = 6,
    /// The force controller's error state (its `ErrorReason` in `drive.error_code`).
    Controller = 7,
}

/// What the drive does about a fault (`StateMachineOutputs::reaction`, `CR_REACTION_*`),
/// ordered: a later fault only ever escalates it.
#[repr(u8)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reaction {
    #[default]
    None = 0,
    /// Keep pressing with the set points frozen at their ramped values.
    HoldForce = 1,
    /// Position loop back to the park position (the pressing force fading at its fall rate).
    Retract = 2,
    /// Force 0.
    TorqueOff = 3,
}

impl Fault {
    /// The reaction to this fault.
    pub const fn reaction(self) -> Reaction {
        use Fault::*;
        match self {
            None => Reaction::None,
            Bouncing | SetPointWatchdog => Reaction::HoldForce,
            ForceAtLimit => Reaction::Retract,
            EncoderJump | EncoderFrozen | FollowingError | Controller => Reaction::TorqueOff,
        }
    }
}

/// A command the current state does not accept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CommandRefused {
    pub command: DriveCommand,
    pub state: DriveState,
}

/// Either parameter set outside its range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateMachineError {
    Drive(ParamError),
    StateMachine(StateMachineParamError),
}

impl StateMachineError {
    /// Error code of the C ABI.
    pub const fn code(self) -> i32 {
        match self {
            StateMachineError::Drive(e) => e.code(),
            StateMachineError::StateMachine(e) => e.code(),
        }
    }
}

/// Inputs of one sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateMachineInputs {
    /// Encoder position and the set points, as for the force controller. The set points are
    /// the targets: the state machine rate-limits them.
    pub drive: DriveInputs,
    /// 1 = the line's control system wrote (or confirmed) the set points since the last
    /// sample: the heartbeat of the set-point watchdog.
    pub set_point_alive: u8,
}

/// Outputs of one sample.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StateMachineOutputs {
    /// The force command and the controller's signals; in the position modes the position
    /// loop's force command, `damping_force` 0 and `force_set_ramped` 0.
    pub drive: DriveOutputs,
    /// Rate-limited damping constant in use (N·s/m).
    pub damping_constant_ramped: f64,
    /// Profile position, speed (the position loop's reference; in force control the position).
    pub position_ref: f64,
    pub speed_ref: f64,
    /// x_act − x_ref in the position modes (m), else 0.
    pub following_error: f64,
    /// `DriveState` as u8.
    pub state: u8,
    /// `Fault` as u8.
    pub fault: u8,
    /// `Reaction` as u8.
    pub reaction: u8,
}

/// How the force command is made in a state.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    Off,
    Position,
    Force,
}

/// Per-sample forms of the parameters, computed once.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
struct Steps {
    force_rise: f64,
    force_fall: f64,
    damping_rise: f64,
    damping_fall: f64,
    /// Sample counts past which a fault trips (`u64::MAX`: off).
    frozen_samples: u64,
    force_limit_samples: u64,
    watchdog_samples: u64,
    dwell_samples: u64,
    /// `encoder_jump_limit` finite (an infinite one never trips: nothing to check).
    jump_checked: bool,
}

/// Samples in `time` (s): a count exceeding it is "longer than time"; inf saturates to
/// `u64::MAX` (never exceeded).
fn samples_in(time: f64, sample_time: f64) -> u64 {
    (time / sample_time) as u64
}

impl Steps {
    fn new(p: &StateMachineParams, t: f64) -> Self {
        Steps {
            force_rise: p.force_ramp_up * t,
            force_fall: p.force_ramp_down * t,
            damping_rise: p.damping_ramp_up * t,
            damping_fall: p.damping_ramp_down * t,
            frozen_samples: samples_in(p.encoder_frozen_time, t),
            force_limit_samples: samples_in(p.force_limit_time, t),
            watchdog_samples: samples_in(p.watchdog_time, t),
            dwell_samples: samples_in(p.roll_change_dwell, t),
            jump_checked: p.encoder_jump_limit < f64::INFINITY,
        }
    }
}

/// The state machine of one drive. All mutable state lives here; no allocation, no panic.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveStateMachine {
    controller: DriveController,
    params: StateMachineParams,
    steps: Steps,
    profile: Profile,
    target: f64,
    force_set_ramped: f64,
    damping_ramped: f64,
    /// Force carried into a position mode, fading to 0 at the fall rate.
    force_bias: f64,
    /// The position loop's command held for the next sample (computation delay).
    delayed_command: f64,
    /// Last finite encoder reading.
    position_prev: f64,
    frozen_count: u64,
    limited_count: u64,
    since_alive: u64,
    dwell_count: u64,
    state: DriveState,
    /// State in which the fault occurred.
    fault_state: DriveState,
    fault: Fault,
    reaction: Reaction,
    started: bool,
    /// The conditions of the straight path (`step_pressing_steady`) that hold from sample to
    /// sample on it: refreshed (`refresh_pressing_ready`) by every other change of the state.
    pressing_ready: bool,
}

impl DriveStateMachine {
    /// A state machine in Disabled, or the first parameter outside its range.
    pub fn new(drive: DriveParams, params: StateMachineParams) -> Result<Self, StateMachineError> {
        let controller = DriveController::new(drive).map_err(StateMachineError::Drive)?;
        params.validate().map_err(StateMachineError::StateMachine)?;
        let mut machine = DriveStateMachine {
            controller,
            steps: Steps::new(&params, drive.sample_time),
            params,
            profile: Profile::at(0.0),
            target: 0.0,
            force_set_ramped: 0.0,
            damping_ramped: 0.0,
            force_bias: 0.0,
            delayed_command: 0.0,
            position_prev: 0.0,
            frozen_count: 0,
            limited_count: 0,
            since_alive: 0,
            dwell_count: 0,
            state: DriveState::Disabled,
            fault_state: DriveState::Disabled,
            fault: Fault::None,
            reaction: Reaction::None,
            started: false,
            pressing_ready: false,
        };
        machine.refresh_pressing_ready();
        Ok(machine)
    }

    /// Pressing, the fault reaction not torque off, both started, the force-at-limit count
    /// at 0, the controller's steady case ready for the ramped force set point
    /// (`DriveController::steady_ready`) and the ramped damping constant valid: what the
    /// straight path needs of the state and does not change. Called at the end of every
    /// method that changes the state otherwise.
    fn refresh_pressing_ready(&mut self) {
        self.pressing_ready = self.started
            && self.state == DriveState::Pressing
            && self.reaction != Reaction::TorqueOff
            && self.limited_count == 0
            && self.controller.steady_ready(self.force_set_ramped)
            && self.damping_ramped >= 0.0
            && self.damping_ramped.is_finite();
    }

    /// Start pressing in a steady state (the simulation's rolls touching from the start): the
    /// force controller's `reset(position, speed, force)`, the ramps at `force` and
    /// `damping_constant`. A non-finite argument trips the controller's error state and so
    /// the Controller fault.
    pub fn start_pressing(&mut self, position: f64, speed: f64, force: f64, damping_constant: f64) {
        self.controller.reset(position, speed, force);
        self.clear_fault();
        self.started = true;
        self.position_prev = if position.is_finite() { position } else { 0.0 };
        self.profile = Profile::at(self.position_prev);
        self.force_set_ramped = if force.is_finite() { force } else { 0.0 };
        self.damping_ramped = if damping_constant.is_finite() {
            damping_constant
        } else {
            0.0
        };
        self.state = DriveState::Pressing;
        if self.controller.error_reason() != crate::ErrorReason::None {
            self.enter_fault(Fault::Controller);
        }
        self.refresh_pressing_ready();
    }

    /// Start at standstill (enabled, holding) at `position`, the drive at rest.
    pub fn start_standstill(&mut self, position: f64) {
        self.started = true;
        self.position_prev = if position.is_finite() { position } else { 0.0 };
        self.controller.reset(self.position_prev, 0.0, 0.0);
        self.clear_fault();
        self.enter_position_mode(DriveState::Standstill, self.position_prev, 0.0);
        self.refresh_pressing_ready();
    }

    pub fn state(&self) -> DriveState {
        self.state
    }

    pub fn fault(&self) -> Fault {
        self.fault
    }

    pub fn reaction(&self) -> Reaction {
        self.reaction
    }

    /// The state in which the latched fault occurred.
    pub fn fault_origin(&self) -> DriveState {
        self.fault_state
    }

    /// The rate-limited damping constant in use (N·s/m), as the last `step` output it.
    pub fn damping_constant_ramped(&self) -> f64 {
        self.damping_ramped
    }

    /// The force controller of the Pressing state.
    pub fn controller(&self) -> &DriveController {
        &self.controller
    }

    pub fn params(&self) -> &StateMachineParams {
        &self.params
    }

    /// Replace both parameter sets at run time, keeping the state; refused, with the old
    /// parameters kept, when one is outside its range.
    pub fn set_params(
        &mut self,
        drive: DriveParams,
        params: StateMachineParams,
    ) -> Result<(), StateMachineError> {
        drive.validate().map_err(StateMachineError::Drive)?;
        params.validate().map_err(StateMachineError::StateMachine)?;
        self.controller
            .set_params(drive)
            .map_err(StateMachineError::Drive)?;
        self.steps = Steps::new(&params, drive.sample_time);
        self.params = params;
        self.refresh_pressing_ready();
        Ok(())
    }

    /// The runtime path of the set-point ramps (SetRampUp / SetRampDown of NipForce and
    /// DampingConstant): rise and fall rates of force (N/s) and damping constant
    /// ((N·s/m)/s). Refused, the old rates kept, when one is outside (0, inf].
    pub fn set_ramps(
        &mut self,
        force_up: f64,
        force_down: f64,
        damping_up: f64,
        damping_down: f64,
    ) -> Result<(), StateMachineParamError> {
        let p = StateMachineParams {
            force_ramp_up: force_up,
            force_ramp_down: force_down,
            damping_ramp_up: damping_up,
            damping_ramp_down: damping_down,
            ..self.params
        };
        p.validate()?;
        self.steps = Steps::new(&p, self.controller.params().sample_time);
        self.params = p;
        Ok(())
    }

    /// Whether the current state accepts `command`.
    pub fn accepts(&self, command: DriveCommand) -> bool {
        use DriveState as S;
        let latched = self.fault != Fault::None;
        match command {
            DriveCommand::Acknowledge | DriveCommand::Disable => true,
            DriveCommand::Enable => matches!(self.state, S::Disabled | S::Standstill) && !latched,
            DriveCommand::Approach => matches!(
                self.state,
                S::Standstill | S::Approach | S::Retract | S::RollChange
            ),
            DriveCommand::Retract => matches!(
                self.state,
                S::Standstill | S::Approach | S::Pressing | S::Retract | S::RollChange
            ),
            DriveCommand::RollChange => matches!(
                self.state,
                S::Standstill | S::Approach | S::Pressing | S::Retract | S::RollChange
            ),
        }
    }

    /// Act on a command at the next sample; refused (nothing changes) when the state does
    /// not accept it: in Fault only Acknowledge and Disable are accepted (PLCopen: an error
    /// blocks commands until acknowledged).
    pub fn command(&mut self, command: DriveCommand) -> Result<(), CommandRefused> {
        if !self.accepts(command) {
            return Err(CommandRefused {
                command,
                state: self.state,
            });
        }
        let x = self.position_prev;
        match command {
            DriveCommand::Disable => self.state = DriveState::Disabled,
            DriveCommand::Enable => {
                if self.state == DriveState::Disabled {
                    self.controller.reset(x, 0.0, 0.0);
                    self.enter_position_mode(DriveState::Standstill, x, 0.0);
                }
            }
            DriveCommand::Approach => self.target_mode(DriveState::Approach),
            DriveCommand::Retract => self.target_mode(DriveState::Retract),
            DriveCommand::RollChange => self.target_mode(DriveState::RollChange),
            DriveCommand::Acknowledge => self.acknowledge(),
        }
        self.refresh_pressing_ready();
        Ok(())
    }

    /// Switch to a position mode with its target, from force control bumplessly.
    fn target_mode(&mut self, state: DriveState) {
        if self.state == state {
            return;
        }
        if self.state == DriveState::Pressing {
            let held = self.controller.held_command();
            self.enter_position_mode(state, self.position_prev, held);
        } else {
            self.state = state;
            self.dwell_count = 0;
        }
        self.target = self.target_of(state);
    }

    fn target_of(&self, state: DriveState) -> f64 {
        match state {
            DriveState::Approach => self.params.approach_position,
            DriveState::Retract => self.params.park_position,
            DriveState::RollChange => self.params.roll_change_position,
            _ => self.profile.position,
        }
    }

    /// Enter a position mode at rest at `position`, carrying `force` (the command of the
    /// last sample) as the bias that fades.
    fn enter_position_mode(&mut self, state: DriveState, position: f64, force: f64) {
        self.state = state;
        self.profile = Profile::at(position);
        self.target = if state == DriveState::Standstill {
            position
        } else {
            self.target_of(state)
        };
        self.force_bias = force;
        self.delayed_command = force;
        self.force_set_ramped = 0.0;
        self.frozen_count = 0;
        self.dwell_count = 0;
    }

    fn clear_fault(&mut self) {
        self.fault = Fault::None;
        self.reaction = Reaction::None;
        self.limited_count = 0;
        self.since_alive = 0;
    }

    /// Clear the fault; the controller leaves its error state too (always, as
    /// `DriveController::acknowledge`). After hold force: Pressing, the ramps going on from
    /// the held values; after retract: Retract on to park; after torque off: Pressing again
    /// (the force ramping up from 0) if the fault came while pressing, else Standstill
    /// holding where the roll stands. In Disabled the state stays.
    fn acknowledge(&mut self) {
        self.controller.acknowledge();
        let reaction = self.reaction;
        let from = self.fault_state;
        self.clear_fault();
        if self.state != DriveState::Fault {
            return;
        }
        match reaction {
            Reaction::HoldForce => self.state = DriveState::Pressing,
            Reaction::Retract => self.state = DriveState::Retract,
            Reaction::TorqueOff | Reaction::None => {
                if from == DriveState::Pressing {
                    self.state = DriveState::Pressing;
                    self.force_set_ramped = 0.0;
                } else {
                    let x = self.position_prev;
                    self.enter_position_mode(DriveState::Standstill, x, 0.0);
                }
            }
        }
    }

    /// Latch `fault` (the first one is kept) and escalate the reaction.
    #[cold]
    fn enter_fault(&mut self, fault: Fault) {
        if self.state == DriveState::Disabled {
            return;
        }
        if self.fault == Fault::None {
            self.fault = fault;
            self.fault_state = self.state;
        }
        let reaction = fault.reaction();
        if reaction > self.reaction {
            self.reaction = reaction;
            if reaction == Reaction::Retract {
                // From force control: the position loop takes over at the held command.
                let held = self.controller.held_command();
                let x = self.position_prev;
                self.enter_position_mode(DriveState::Fault, x, held);
                self.target = self.params.park_position;
            }
            if reaction == Reaction::TorqueOff {
                self.force_set_ramped = 0.0;
            }
        }
        self.state = DriveState::Fault;
    }

    #[inline]
    fn mode(&self) -> Mode {
        match (self.state, self.reaction) {
            (DriveState::Disabled, _) | (DriveState::Fault, Reaction::TorqueOff) => Mode::Off,
            (DriveState::Pressing, _) | (DriveState::Fault, Reaction::HoldForce) => Mode::Force,
            _ => Mode::Position,
        }
    }

    /// One sample. Every output is finite whatever the inputs.
    #[inline]
    pub fn step(&mut self, input: &StateMachineInputs) -> StateMachineOutputs {
        match self.step_pressing_steady(input) {
            Some(out) => out,
            None => self.step_general(input),
        }
    }

    /// The winding's sample, a straight path: Pressing with nothing pending (the set-point
    /// ramps at their targets, no encoder jump, the watchdog not due, no fault reaction), the
    /// force controller in its steady case (`DriveController::step_steady`) and no fault
    /// from its outputs (force at its limit too long, bouncing). Then the outputs and the
    /// state are those of `step_general`, bit for bit: every branch it skips is one of these
    /// conditions (`straight_path_tests.rs` compares the two on random sequences through
    /// every state). Otherwise `None`, nothing changed.
    /// Public for a plant's dedicated loop over such samples (`step` is this, then
    /// `step_general` when it returns `None`).
    #[inline(always)]
    pub fn step_pressing_steady(
        &mut self,
        input: &StateMachineInputs,
    ) -> Option<StateMachineOutputs> {
        let target = &input.drive;
        let x = target.position;
        let since_alive = if input.set_point_alive != 0 {
            0
        } else {
            self.since_alive.saturating_add(1)
        };
        // With the ramps' values equal to their targets (same bits) the controller's inputs
        // are `target` itself (`force_control`'s substitutions change nothing).
        let quiet = self.pressing_ready
            & (since_alive <= self.steps.watchdog_samples)
            & (self.force_set_ramped.to_bits() == target.force_set.to_bits())
            & (self.damping_ramped.to_bits() == target.damping_constant.to_bits());
        // An encoder jump (a NaN reading is no jump here: the controller refuses it).
        if !quiet
            || (self.steps.jump_checked
                && libm::fabs(x - self.position_prev) > self.params.encoder_jump_limit)
        {
            return None;
        }
        let bounce_speed = self.params.bounce_speed;
        // Not limited (`step_steady`): the force-at-limit count stays 0, no fault.
        let drive = self
            .controller
            .step_steady(target, |d| d.diff_speed <= bounce_speed)?;
        // The controller took x: it is finite (its quantised reading is, and a non-finite
        // reading quantises to a non-finite one).
        self.position_prev = x;
        self.since_alive = since_alive;
        Some(StateMachineOutputs {
            drive,
            damping_constant_ramped: self.damping_ramped,
            position_ref: x,
            speed_ref: drive.speed_act,
            following_error: 0.0,
            state: DriveState::Pressing as u8,
            fault: self.fault as u8,
            reaction: self.reaction as u8,
        })
    }

    /// One sample through every check of every state (`step` takes the straight path of
    /// `step_pressing_steady` where it gives the same bits).
    #[inline(never)]
    pub(crate) fn step_general(&mut self, input: &StateMachineInputs) -> StateMachineOutputs {
        let x = input.drive.position;
        if !self.started {
            // The first reading: the position enabled (before any sample) is held from here.
            self.started = true;
            self.position_prev = if x.is_finite() { x } else { 0.0 };
            self.profile = Profile::at(self.position_prev);
            self.controller.reset(self.position_prev, 0.0, 0.0);
            if self.state == DriveState::Standstill {
                self.target = self.position_prev;
            }
        }
        self.since_alive = if input.set_point_alive != 0 {
            0
        } else {
            self.since_alive.saturating_add(1)
        };
        let jump = libm::fabs(x - self.position_prev) > self.params.encoder_jump_limit;
        let unchanged = x == self.position_prev;
        if x.is_finite() {
            self.position_prev = x;
        }
        // The damping constant follows its target in every state but a fault (held there),
        // so force control starts with the value in use. A non-finite or negative target is
        // passed to the controller unchanged (it trips on it) and not ramped.
        let b = input.drive.damping_constant;
        // At its target (the steady state, the same bits) the ramp leaves it there: nothing
        // to compute.
        if self.state != DriveState::Fault
            && b >= 0.0
            && b.is_finite()
            && self.damping_ramped.to_bits() != b.to_bits()
        {
            let s = &self.steps;
            self.damping_ramped =
                rate_limited(self.damping_ramped, b, s.damping_rise, s.damping_fall);
        }
        if jump && self.mode() != Mode::Off {
            self.enter_fault(Fault::EncoderJump);
        }
        let mut out = match self.mode() {
            Mode::Force => self.force_control(input),
            Mode::Position => self.position_control(input, unchanged),
            Mode::Off => self.torque_off(input),
        };
        out.state = self.state as u8;
        out.fault = self.fault as u8;
        out.reaction = self.reaction as u8;
        self.refresh_pressing_ready();
        out
    }

    /// Force control (Pressing, or holding the force on a fault): the controller, its set
    /// points rate-limited (frozen while holding). A non-finite or negative target passes
    /// unchanged so the controller trips on it.
    #[inline]
    fn force_control(&mut self, input: &StateMachineInputs) -> StateMachineOutputs {
        let target = input.drive;
        if self.state == DriveState::Pressing {
            let s = &self.steps;
            if target.force_set.is_finite()
                && self.force_set_ramped.to_bits() != target.force_set.to_bits()
            {
                self.force_set_ramped = rate_limited(
                    self.force_set_ramped,
                    target.force_set,
                    s.force_rise,
                    s.force_fall,
                );
            }
        }
        let valid_b = target.damping_constant >= 0.0 && target.damping_constant.is_finite();
        let inner = DriveInputs {
            position: target.position,
            force_set: if target.force_set.is_finite() {
                self.force_set_ramped
            } else {
                target.force_set
            },
            damping_constant: if valid_b {
                self.damping_ramped
            } else {
                target.damping_constant
            },
            damping_enabled: target.damping_enabled,
        };
        let mut drive = self.controller.step(&inner);
        if drive.error != 0 {
            self.enter_fault(Fault::Controller);
        } else if self.state == DriveState::Pressing {
            self.limited_count = if drive.limited != 0 {
                self.limited_count.saturating_add(1)
            } else {
                0
            };
            if self.limited_count > self.steps.force_limit_samples {
                self.enter_fault(Fault::ForceAtLimit);
            } else if drive.diff_speed > self.params.bounce_speed {
                self.enter_fault(Fault::Bouncing);
            } else if self.since_alive > self.steps.watchdog_samples {
                self.enter_fault(Fault::SetPointWatchdog);
            }
        }
        if self.reaction == Reaction::TorqueOff {
            self.force_set_ramped = 0.0;
        }
        let tracking = self.state == DriveState::Pressing;
        drive.force_set_ramped = self.force_set_ramped;
        drive.in_force = (drive.limited == 0
            && drive.error == 0
            && tracking
            && self.force_set_ramped == target.force_set) as u8;
        StateMachineOutputs {
            drive,
            damping_constant_ramped: self.damping_ramped,
            position_ref: self.position_prev,
            speed_ref: drive.speed_act,
            ..StateMachineOutputs::default()
        }
    }

    /// The controller stepped with no force and no damping: its speed filter and input
    /// checks keep running; its error state trips the Controller fault.
    fn step_idle_controller(&mut self, input: &StateMachineInputs) -> DriveOutputs {
        let idle = DriveInputs {
            position: input.drive.position,
            force_set: 0.0,
            damping_constant: 0.0,
            damping_enabled: 0,
        };
        self.controller.step(&idle)
    }

    /// The position modes: profile, position loop, following-error and encoder checks,
    /// contact detection (Approach), arrival (Retract, RollChange).
    fn position_control(
        &mut self,
        input: &StateMachineInputs,
        unchanged: bool,
    ) -> StateMachineOutputs {
        let drive = self.step_idle_controller(input);
        let p = self.params;
        let peak = self.controller.params().peak_force;
        let t = self.controller.params().sample_time;
        let limits = ProfileLimits {
            speed: if self.state == DriveState::Approach {
                p.approach_speed
            } else {
                p.max_speed
            },
            acceleration: p.max_acceleration,
            jerk: p.max_jerk,
        };
        self.profile.step(self.target, &limits, t);
        let s = self.steps;
        self.force_bias = rate_limited(self.force_bias, 0.0, s.force_fall, s.force_fall);
        let x = self.position_prev;
        let speed = drive.speed_act;
        let reference = self.profile;
        let following_error = x - reference.position;
        let demanded = self.force_bias
            + p.position_gain * following_error
            + p.velocity_gain * (speed - reference.speed)
            - p.feedforward_mass * reference.acceleration;
        // Finite: every term is (validated gains, finite state); a guard all the same.
        let demanded = if demanded.is_finite() { demanded } else { 0.0 };
        let command = within(demanded, peak);
        let limited = libm::fabs(demanded) > peak;

        // Faults of the position modes.
        let moving = libm::fabs(reference.speed) * p.encoder_frozen_time
            > 2.0 * self.controller.params().encoder_resolution;
        self.frozen_count = if unchanged && moving {
            self.frozen_count.saturating_add(1)
        } else {
            0
        };
        if drive.error != 0 {
            self.enter_fault(Fault::Controller);
        } else if libm::fabs(following_error) > p.following_error_limit {
            self.enter_fault(Fault::FollowingError);
        } else if self.frozen_count > s.frozen_samples {
            self.enter_fault(Fault::EncoderFrozen);
        }
        if self.mode() == Mode::Off {
            return self.torque_off_outputs(drive);
        }

        let applied = if self.controller.params().computation_delay != 0 {
            self.delayed_command
        } else {
            command
        };
        self.delayed_command = command;

        match self.state {
            DriveState::Approach if command >= p.contact_force || x <= p.contact_position => {
                // Contact: bumpless switch to force control, starting from the command less
                // the damping force the controller will add (none with the suppression on:
                // its reset makes diff_speed 0; without it diff_speed = speed_act).
                let damping = if input.drive.damping_enabled != 0
                    && self.controller.params().suppression_time_constant == 0.0
                {
                    self.damping_ramped * speed
                } else {
                    0.0
                };
                let start = command - damping;
                self.controller.reset(x, speed, start);
                self.force_set_ramped = start;
                self.state = DriveState::Pressing;
            }
            DriveState::Retract if reference.arrived(p.park_position) => {
                self.state = DriveState::Standstill;
                self.target = p.park_position;
            }
            DriveState::RollChange if reference.arrived(p.roll_change_position) => {
                if self.dwell_count >= s.dwell_samples {
                    self.state = DriveState::Approach;
                    self.target = p.approach_position;
                }
                self.dwell_count = self.dwell_count.saturating_add(1);
            }
            _ => {}
        }
        let mut out = drive;
        out.force_command = applied;
        out.damping_force = 0.0;
        out.force_set_ramped = self.force_set_ramped;
        out.limited = limited as u8;
        out.in_force = 0;
        StateMachineOutputs {
            drive: out,
            damping_constant_ramped: self.damping_ramped,
            position_ref: reference.position,
            speed_ref: reference.speed,
            following_error,
            ..StateMachineOutputs::default()
        }
    }

    fn torque_off(&mut self, input: &StateMachineInputs) -> StateMachineOutputs {
        let drive = self.step_idle_controller(input);
        self.torque_off_outputs(drive)
    }

    fn torque_off_outputs(&mut self, drive: DriveOutputs) -> StateMachineOutputs {
        self.delayed_command = 0.0;
        self.force_bias = 0.0;
        self.force_set_ramped = 0.0;
        let mut out = drive;
        out.force_command = 0.0;
        out.damping_force = 0.0;
        out.force_set_ramped = 0.0;
        out.limited = 0;
        out.in_force = 0;
        StateMachineOutputs {
            drive: out,
            damping_constant_ramped: self.damping_ramped,
            position_ref: self.position_prev,
            ..StateMachineOutputs::default()
        }
    }
}
