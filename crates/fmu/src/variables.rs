//! The inputs and outputs of each FMU, in value-reference order: the single list from which
//! the FMU answers `fmi2Get*`/`fmi2Set*` and the exporter writes `modelDescription.xml`
//! (`describe`). Parameters follow from value reference `FIRST_PARAMETER` on, in the order of
//! the exporter's `resources/fmu.json` (the parameter table's records).

use serde::Serialize;

/// Value reference of the first parameter.
pub const FIRST_PARAMETER: u32 = 1000;

/// Which FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// One drive's controller (paper Fig. 3), sampled at its sample time.
    Controller,
    /// The lumped winder with the drives' force command as input.
    Plant,
    /// Plant and controllers, the scenario's schedule acting inside.
    Winder,
}

impl Kind {
    pub fn parse(name: &str) -> Option<Kind> {
        match name {
            "controller" => Some(Kind::Controller),
            "plant" => Some(Kind::Plant),
            "winder" => Some(Kind::Winder),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Type {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Causality {
    Input,
    Output,
}

/// Every signal any of the FMUs reads or writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    Position,
    ForceSet,
    DampingConstant,
    DampingEnabled,
    SetPointAlive,
    Enable,
    Disable,
    Approach,
    Retract,
    RollChange,
    Acknowledge,
    ExcitationForce,
    ForceCommand,
    SpeedAct,
    DiffSpeed,
    DampingForce,
    ForceSetRamped,
    Limited,
    DriveError,
    ErrorCode,
    DriveState,
    DriveFault,
    DriveReaction,
    PositionRef,
    CommandsRefused,
    XAct,
    XW,
    XCw,
    XS,
    XP,
    VW,
    VCw,
    VS,
    VP,
    Delta,
    FNip,
    FMot,
    Radius,
    Bouncing,
    LiftOffs,
}

/// Name, type, unit, description of a signal (the `timeseries.parquet` column names where
/// one exists).
pub const fn info(s: Signal) -> (&'static str, Type, &'static str, &'static str) {
    use Signal::*;
    use Type::*;
    match s {
        Position => ("position", Real, "m", "encoder position x_act of the drive (slider relative to the frame, +z away from the mill roll)"),
        ForceSet => ("force_set", Real, "N", "force set point (pressing force)"),
        DampingConstant => ("damping_constant", Real, "N*s/m", "damping constant B_L of the speed controller"),
        DampingEnabled => ("damping_enabled", Boolean, "", "electronic damping (speed controller) on"),
        SetPointAlive => ("set_point_alive", Boolean, "", "the set points were written (or confirmed) since the last step: the heartbeat of the set-point watchdog (operation.watchdog_time)"),
        Enable => ("enable", Boolean, "", "command Enable on a change from false to true: Disabled -> Standstill (position loop holding)"),
        Disable => ("disable", Boolean, "", "command Disable on a change from false to true: torque off (a fault stays latched)"),
        Approach => ("approach", Boolean, "", "command Approach on a change from false to true: the approach profile toward the mill roll, pressing from contact"),
        Retract => ("retract", Boolean, "", "command Retract on a change from false to true: the profile back to operation.park_position"),
        RollChange => ("roll_change", Boolean, "", "command RollChange on a change from false to true: to operation.roll_change_position, the dwell, then Approach"),
        Acknowledge => ("acknowledge", Boolean, "", "command Acknowledge on a change from false to true: clears the fault and the controller's error state (docs/controller.md, the fault table)"),
        ExcitationForce => ("excitation_force", Real, "N", "external force on the contact roll (+z away from the mill roll), added to the scenario's excitations"),
        ForceCommand => ("force_command", Real, "N", "force command of each drive to its current loop"),
        SpeedAct => ("speed_act", Real, "m/s", "filtered actual speed of the drive"),
        DiffSpeed => ("diff_speed", Real, "m/s", "speed without its continuous part (the damped motion)"),
        DampingForce => ("damping_force", Real, "N", "damping force F_d of the drive, before limiting"),
        ForceSetRamped => ("force_set_ramped", Real, "N", "ramped force set point in use"),
        Limited => ("limited", Boolean, "", "the demanded force exceeded the force limit in the last sample"),
        DriveError => ("drive_error", Boolean, "", "the drive is in its error state (force 0 until acknowledged)"),
        ErrorCode => ("error_code", Integer, "", "why the drive is in its error state (CR_REASON_*: 0 none, 1 velocity limit, 2..6 non-finite inputs)"),
        DriveState => ("drive_state", Integer, "", "state of the drive's state machine (CR_STATE_*: 0 disabled, 1 standstill, 2 approach, 3 pressing, 4 retract, 5 roll change, 6 fault)"),
        DriveFault => ("drive_fault", Integer, "", "the first fault since the last acknowledge (CR_FAULT_*: 0 none, 1 encoder jump, 2 encoder frozen, 3 following error, 4 force at limit, 5 bouncing, 6 set-point watchdog, 7 controller)"),
        DriveReaction => ("drive_reaction", Integer, "", "the reaction to the fault (CR_REACTION_*: 0 none, 1 hold force, 2 retract, 3 torque off)"),
        PositionRef => ("position_ref", Real, "m", "reference position of the position loop (in force control: the encoder position)"),
        CommandsRefused => ("commands_refused", Integer, "", "commands the drive's state did not accept so far (each logged as a warning; winder: the scenario's scripted ones too)"),
        XAct => ("x_act", Real, "m", "encoder position x_act = x_s - x_p (absolute): the controller's input"),
        XW => ("x_w", Real, "m", "mill-roll displacement from the initial state"),
        XCw => ("x_cw", Real, "m", "contact-roll displacement from the initial state"),
        XS => ("x_s", Real, "m", "slider displacement from the initial state"),
        XP => ("x_p", Real, "m", "C-frame displacement from the initial state"),
        VW => ("v_w", Real, "m/s", "mill-roll speed"),
        VCw => ("v_cw", Real, "m/s", "contact-roll speed"),
        VS => ("v_s", Real, "m/s", "slider speed"),
        VP => ("v_p", Real, "m/s", "C-frame speed"),
        Delta => ("delta", Real, "m", "penetration of the nip (> 0 pressing, < 0 open)"),
        FNip => ("f_nip", Real, "N", "nip force"),
        FMot => ("f_mot", Real, "N", "total motor force on the slider"),
        Radius => ("radius", Real, "m", "wound-roll radius R_W"),
        Bouncing => ("bouncing", Boolean, "", "the nip is open at this instant (delta below -1 pm)"),
        LiftOffs => ("lift_offs", Integer, "", "lift-offs of the contact roll located by the stepper so far (winder: the bounce events ended so far)"),
    }
}

const PLANT_OUTPUTS: [Signal; 15] = [
    Signal::XAct,
    Signal::XW,
    Signal::XCw,
    Signal::XS,
    Signal::XP,
    Signal::VW,
    Signal::VCw,
    Signal::VS,
    Signal::VP,
    Signal::Delta,
    Signal::FNip,
    Signal::FMot,
    Signal::Radius,
    Signal::Bouncing,
    Signal::LiftOffs,
];

const CONTROLLER_OUTPUTS: [Signal; 8] = [
    Signal::ForceCommand,
    Signal::SpeedAct,
    Signal::DiffSpeed,
    Signal::DampingForce,
    Signal::ForceSetRamped,
    Signal::Limited,
    Signal::DriveError,
    Signal::ErrorCode,
];

/// The state machine's outputs (the controller FMU adds `position_ref`).
const MACHINE_OUTPUTS: [Signal; 4] = [
    Signal::DriveState,
    Signal::DriveFault,
    Signal::DriveReaction,
    Signal::CommandsRefused,
];

/// The commands of the drive's state machine, one Boolean input each (its rising edge).
const COMMANDS: [Signal; 6] = [
    Signal::Enable,
    Signal::Disable,
    Signal::Approach,
    Signal::Retract,
    Signal::RollChange,
    Signal::Acknowledge,
];

/// The state machine's command of a command input.
pub fn command_of(s: Signal) -> Option<contactroll_control::DriveCommand> {
    use contactroll_control::DriveCommand as C;
    Some(match s {
        Signal::Enable => C::Enable,
        Signal::Disable => C::Disable,
        Signal::Approach => C::Approach,
        Signal::Retract => C::Retract,
        Signal::RollChange => C::RollChange,
        Signal::Acknowledge => C::Acknowledge,
        _ => return None,
    })
}

/// The inputs, then the outputs, of `kind`; value reference = index + 1.
pub fn signals(kind: Kind) -> Vec<(Signal, Causality)> {
    let inputs: Vec<Signal> = match kind {
        Kind::Controller => [
            Signal::Position,
            Signal::ForceSet,
            Signal::DampingConstant,
            Signal::DampingEnabled,
            Signal::SetPointAlive,
        ]
        .iter()
        .chain(&COMMANDS)
        .copied()
        .collect(),
        Kind::Plant => vec![Signal::ForceCommand, Signal::ExcitationForce],
        Kind::Winder => [
            Signal::ForceSet,
            Signal::DampingConstant,
            Signal::DampingEnabled,
        ]
        .iter()
        .chain(&COMMANDS)
        .copied()
        .collect(),
    };
    let outputs: Vec<Signal> = match kind {
        Kind::Controller => CONTROLLER_OUTPUTS
            .iter()
            .chain(&MACHINE_OUTPUTS)
            .chain(&[Signal::PositionRef])
            .copied()
            .collect(),
        Kind::Plant => PLANT_OUTPUTS.to_vec(),
        Kind::Winder => PLANT_OUTPUTS
            .iter()
            .chain(&CONTROLLER_OUTPUTS)
            .chain(&MACHINE_OUTPUTS)
            .copied()
            .collect(),
    };
    inputs
        .iter()
        .map(|&s| (s, Causality::Input))
        .chain(outputs.into_iter().map(|s| (s, Causality::Output)))
        .collect()
}

/// The signal of value reference `vr` in `kind`.
pub fn signal(kind: Kind, vr: u32) -> Option<(Signal, Causality)> {
    let i = usize::try_from(vr).ok()?.checked_sub(1)?;
    signals(kind).get(i).copied()
}

/// The description of one input or output for the exporter.
#[derive(Debug, Serialize)]
pub struct Described {
    pub name: &'static str,
    pub value_reference: u32,
    #[serde(rename = "type")]
    pub type_: Type,
    pub causality: Causality,
    pub unit: &'static str,
    pub description: &'static str,
    /// The input's start value (the scenario's initial value); none for outputs.
    pub start: Option<f64>,
}
