"""The parameter table: one record per scenario parameter.

This table is the single source of the scenario schema (:mod:`contactroll.scenario`), of the
generated reference ``docs/parameters.md`` (:func:`parameters_markdown`) and, later, of the
OPC UA nodes and HMI forms. Every record carries a dotted name (``"drive.damping_constant"``),
the SI unit, the allowed range, the default, a one-line description and whether an operator may
change it while the drive runs.

Excitation parameters are named ``excitation.<key>`` and apply to the kinds listed in
:attr:`Parameter.kinds`; their amplitude-like values take the unit of the excitation target
(``N`` for a force on a mass, ``m`` for a displacement of the wound-roll surface), written
``"N|m"`` in the table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "REQUIRED",
    "Range",
    "Parameter",
    "PARAMETERS",
    "EXCITATION_KINDS",
    "DRIVE_TYPES",
    "CONVENTIONAL_DRIVES",
    "BACKLASH_PLACES",
    "ROLL_KINDS",
    "ROLL_TARGETS",
    "MATERIAL_NAMES",
    "FORCE_TARGETS",
    "TARGETS",
    "SECTIONS",
    "parameter",
    "section_parameters",
    "excitation_parameters",
    "runtime_writable",
    "parameters_markdown",
]

inf = math.inf


class _Required:
    """Marker of a parameter without a default: the scenario file must give it."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()

#: Masses an excitation force may act on.
FORCE_TARGETS = ("mill_roll", "contact_roll", "slider", "frame")
#: All excitation targets: the force targets and the wound-roll surface (a displacement).
TARGETS = FORCE_TARGETS + ("surface",)
#: Excitation kinds, as in docs/scenario-format.md.
EXCITATION_KINDS = (
    "sine",
    "sweep",
    "multisine",
    "noise",
    "rectangle",
    "triangle",
    "step",
    "impulse",
    "film_stack",
    "runout",
    "unbalance",
)
#: Films with a stack-test law in contactroll.film.MATERIALS (``nip.material``, any case).
MATERIAL_NAMES = ("PET", "BOPP", "PP", "PE", "PA", "PAPER")
#: Kinds that always act on the wound-roll surface.
SURFACE_ONLY_KINDS = ("film_stack", "runout")
#: Kinds that sit on a roll: the wound roll (``mill_roll``, the default) or the contact roll.
ROLL_KINDS = ("unbalance",)
ROLL_TARGETS = ("mill_roll", "contact_roll")

#: Values of ``drive.type``; the conventional drives and those with a cylinder.
DRIVE_TYPES = ("linear_motor", "pneumatic", "hydraulic", "spindle_spring")
CONVENTIONAL_DRIVES = DRIVE_TYPES[1:]
CYLINDERS = ("pneumatic", "hydraulic")
#: Values of ``drive.backlash_place``.
BACKLASH_PLACES = ("drive_slider", "roll_bearing", "spindle_nut")

#: Table sections in file order (``excitation``, ``schedule`` and ``command`` are arrays of
#: tables).
SECTIONS = (
    "",
    "time",
    "record",
    "winding",
    "nip",
    "plant",
    "drive",
    "initial",
    "excitation",
    "schedule",
    "operation",
    "command",
    "distributed",
    "distributed.roll",
    "distributed.segment",
    "distributed.shaft",
    "distributed.profile",
)


@dataclass(frozen=True)
class Range:
    """An interval of allowed values, each end open or closed.

    ``Range(0, inf, min_closed=False)`` is ``(0, inf)``: positive and finite. A closed end at
    infinity, ``Range(0, inf, max_closed=True)`` = ``[0, inf]``, lets ``inf`` itself through
    (the "ideal" setting of a limit).
    """

    min: float = -inf
    max: float = inf
    min_closed: bool = True
    max_closed: bool = False

    @property
    def unbounded(self) -> bool:
        """Whether every finite number is allowed."""
        return self.min == -inf and self.max == inf

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies inside the interval (NaN never does)."""
        if math.isnan(value):
            return False
        lo_ok = value >= self.min if self.min_closed else value > self.min
        hi_ok = value <= self.max if self.max_closed else value < self.max
        return lo_ok and hi_ok

    def __str__(self) -> str:
        return (
            f"{'[' if self.min_closed else '('}{_fmt(self.min)}, "
            f"{_fmt(self.max)}{']' if self.max_closed else ')'}"
        )


def _fmt(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if float(x).is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:g}"


def closed(lo: float, hi: float) -> Range:
    """``[lo, hi]``."""
    return Range(lo, hi, True, True)


def positive(hi: float = inf, hi_closed: bool = False) -> Range:
    """``(0, hi)`` or ``(0, hi]``."""
    return Range(0.0, hi, False, hi_closed)


def nonneg(hi: float = inf, hi_closed: bool = False) -> Range:
    """``[0, hi)`` or ``[0, hi]``."""
    return Range(0.0, hi, True, hi_closed)


ANY = Range(-inf, inf, False, False)


@dataclass(frozen=True)
class Parameter:
    """One scenario parameter.

    Attributes
    ----------
    name : str
        Dotted name, ``section.key`` (top-level keys have no section).
    unit : str
        SI unit as pint reads it (``"N*s/m"``, ``"1"`` for a pure number, ``"N|m"`` for the
        unit of the excitation target); empty for non-quantities.
    kind : str
        Value type: ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"choice"``,
        ``"float_list"`` (a table column), ``"window"`` (``[t0, t1]``), ``"windows"`` (a list
        of windows), ``"band"`` (``[f_lo, f_hi]``).
    range : Range or None
        Allowed values (of each element for lists).
    default : Any
        Default value in SI, or :data:`REQUIRED`.
    description : str
        One line.
    runtime_writable : bool
        An operator may change it while the drive runs (OPC UA, HMI, schedule).
    choices : tuple of str
        Allowed strings of a ``"choice"``.
    kinds : tuple of str
        For excitation parameters: the kinds that take this key; for drive parameters: the
        drive types that take it (empty: every type).
    required_for : tuple of str
        For excitation parameters: the kinds for which the key is required.
    """

    name: str
    unit: str
    kind: str
    range: Range | None
    default: Any
    description: str
    runtime_writable: bool = False
    choices: tuple[str, ...] = ()
    kinds: tuple[str, ...] = ()
    required_for: tuple[str, ...] = field(default_factory=tuple)

    @property
    def section(self) -> str:
        """The table the key lives in (``""`` for top-level keys)."""
        return self.name.rpartition(".")[0]

    @property
    def key(self) -> str:
        """The key inside its table."""
        return self.name.rpartition(".")[2]

    @property
    def required(self) -> bool:
        """Whether the file must give the key (for excitation: for some kind)."""
        return self.default is REQUIRED or bool(self.required_for)


P = Parameter
_AMPLITUDE_KINDS = ("sine", "sweep", "noise", "rectangle", "triangle", "step", "runout")
_EXC_COMMON = EXCITATION_KINDS

PARAMETERS: tuple[Parameter, ...] = (
    # -- top level ------------------------------------------------------------------------
    P("name", "", "str", None, "", "short name of the scenario (defaults to the file stem)"),
    P("description", "", "str", None, "", "one line shown by `contactroll scenarios`"),
    P(
        "model",
        "",
        "choice",
        None,
        "lumped",
        "plant model: lumped (paper Fig. 9) or distributed (beams, Fig. 4/5)",
        choices=("lumped", "distributed"),
    ),
    # -- time -----------------------------------------------------------------------------
    P(
        "time.start",
        "s",
        "float",
        ANY,
        0.0,
        "simulation start on the winding clock (t = 0: empty core); < 0 only if the winding"
        " is frozen (a test stand switching on at t = 0)",
    ),
    P(
        "time.end",
        "s",
        "float",
        ANY,
        REQUIRED,
        "simulation end, after `time.start` (or give `time.duration`)",
    ),
    P(
        "time.start_diameter",
        "m",
        "float",
        positive(4.0, True),
        None,
        "diameter first: start where the wound roll has this diameter (instead of `time.start`);"
        " then `time.duration`, and every other time of the file, counts from there",
    ),
    P(
        "time.duration",
        "s",
        "float",
        positive(),
        None,
        "length of the run (instead of `time.end`; required with `time.start_diameter`)",
    ),
    P(
        "time.sample_time",
        "s",
        "float",
        closed(1e-6, 0.01),
        125e-6,
        "controller sample time (inverter rate)",
    ),
    P("time.substeps", "1", "int", closed(1, 1000), 4, "RK4 plant steps per controller sample"),
    P(
        "time.stepper",
        "",
        "choice",
        None,
        "auto",
        "plant integration between samples: `auto` steps exactly (transition matrix) while the"
        " nip surely stays closed and linear, RK4 with located events otherwise; `rk4` always"
        " RK4",
        choices=("auto", "rk4"),
    ),
    P(
        "time.threads",
        "1",
        "int",
        closed(0, 64),
        1,
        "threads a long lumped run is split over in time, each later part warmed up from the"
        " scenario's initial condition and accepted only where its state has converged onto"
        " the earlier one's (equal to the sequential run to round-off; docs/design.md); 1"
        " sequential, 0 the available cores; a run too short, or with state of its own outside"
        " the compared one (noise, rectangle, triangle, multisine, conventional drives,"
        " commands), runs sequentially",
    ),
    P(
        "time.analysis_window",
        "s",
        "window",
        ANY,
        None,
        "window of spectra and dominant frequencies, inside [start, end] (default: whole span)",
    ),
    # -- record ---------------------------------------------------------------------------
    P("record.every", "1", "int", Range(1, inf), 1, "record every N-th controller sample"),
    P(
        "record.windows",
        "s",
        "windows",
        ANY,
        (),
        "record only inside these [t0, t1] windows (empty: everything)",
    ),
    # -- winding --------------------------------------------------------------------------
    P(
        "winding.frozen",
        "",
        "bool",
        None,
        False,
        "radius, mass and film stiffness stay at their values at `time.start`",
    ),
    P("winding.core_radius", "m", "float", positive(2.0, True), REQUIRED, "radius of the core"),
    P("winding.film_thickness", "m", "float", closed(1e-7, 1e-3), REQUIRED, "film thickness h"),
    P("winding.speed", "m/s", "float", closed(0.0, 20.0), REQUIRED, "web speed v"),
    P("winding.width", "m", "float", positive(12.0, True), REQUIRED, "film width w"),
    P(
        "winding.film_density",
        "kg/m^3",
        "float",
        positive(5000.0, True),
        None,
        "film density, adds the wound-film mass to M_W (default: the `nip.material`'s;"
        " required without one)",
    ),
    P(
        "winding.final_diameter",
        "m",
        "float",
        positive(4.0, True),
        None,
        "diameter of the full roll: analyses over the winding stop there, a run beyond it is"
        " warned of (default: the end of the nip table)",
    ),
    # -- nip ------------------------------------------------------------------------------
    P(
        "nip.radius",
        "m",
        "float_list",
        positive(),
        None,
        "table abscissa: wound-roll radius R_W, strictly increasing (with `nip.material`:"
        " default 18 radii from the core radius to 1 m)",
    ),
    P(
        "nip.stiffness",
        "N/m",
        "float_list",
        positive(),
        None,
        "C_CW(R_W): stiffness of the wound film in the nip (or derived from `nip.material`)",
    ),
    P(
        "nip.damping",
        "N*s/m",
        "float_list",
        nonneg(),
        None,
        "b_CW(R_W): damping of the wound film in the nip (or derived from `nip.material`)",
    ),
    P(
        "nip.material",
        "",
        "choice",
        None,
        None,
        "derive the stiffness and damping tables from this film's stack-test law"
        " (docs/scenario-format.md, Film materials; any case), instead of giving them",
        choices=MATERIAL_NAMES,
    ),
    P(
        "nip.depth",
        "m",
        "float",
        positive(),
        None,
        "effective compressed depth H of the wound film (default: the material's, PET 61.3 mm)",
    ),
    P(
        "nip.pressing_force",
        "N",
        "float",
        positive(),
        None,
        "line load of the derived table, total (default: the largest force set point)",
    ),
    P(
        "nip.stack_k1",
        "Pa",
        "float",
        positive(),
        None,
        "your film's stack test σ = K1·(exp(K2·ε) − 1): K1 (default: the material's)",
    ),
    P(
        "nip.stack_k2",
        "1",
        "float",
        positive(),
        None,
        "your film's stack test: K2 (default: the material's)",
    ),
    P(
        "nip.loss_factor",
        "1",
        "float",
        nonneg(1.0, True),
        None,
        "loss factor η of the wound film, b_CW = η·C_CW/(2π f_ref) (default: the material's,"
        " else 0.04)",
    ),
    P(
        "nip.loss_reference_frequency",
        "Hz",
        "float",
        positive(),
        None,
        "f_ref where the viscous damping matches η (default: the material's, else 10 Hz)",
    ),
    # -- plant ----------------------------------------------------------------------------
    P(
        "plant.mill_roll_mass",
        "kg",
        "float",
        positive(),
        REQUIRED,
        "M_W without the wound film (mill roll, core, shaft)",
    ),
    P("plant.contact_roll_mass", "kg", "float", positive(), REQUIRED, "M_CW, the contact roll"),
    P(
        "plant.slider_mass",
        "kg",
        "float",
        positive(),
        REQUIRED,
        "M_S, slider incl. motor primary",
    ),
    P("plant.frame_mass", "kg", "float", positive(), REQUIRED, "M_P, the C-frame"),
    P(
        "plant.mill_roll_stiffness",
        "N/m",
        "float",
        positive(),
        REQUIRED,
        "C_W, mill roll and bearing to ground",
    ),
    P(
        "plant.mill_roll_damping",
        "N*s/m",
        "float",
        nonneg(),
        REQUIRED,
        "b_W, mill roll and bearing to ground",
    ),
    P(
        "plant.slider_stiffness",
        "N/m",
        "float",
        positive(),
        REQUIRED,
        "C_S, slider to contact roll",
    ),
    P("plant.slider_damping", "N*s/m", "float", nonneg(), REQUIRED, "b_S, slider to contact roll"),
    P("plant.frame_stiffness", "N/m", "float", positive(), REQUIRED, "C_P, C-frame to ground"),
    P("plant.frame_damping", "N*s/m", "float", nonneg(), REQUIRED, "b_P, C-frame to ground"),
    P(
        "plant.contact_roll_radius",
        "m",
        "float",
        positive(2.0, True),
        REQUIRED,
        "R_CW, radius of the contact roll",
    ),
    # -- drive ----------------------------------------------------------------------------
    P("drive.count", "1", "int", closed(1, 2), 2, "number of drives acting on the slider"),
    P(
        "drive.force_set",
        "N",
        "float",
        nonneg(),
        0.0,
        "total nip-force set point (Force_set)",
        runtime_writable=True,
    ),
    P(
        "drive.line_load",
        "N/m",
        "float",
        nonneg(),
        None,
        "initial nip force per film width, instead of `drive.force_set` (= line_load ×"
        " winding.width)",
    ),
    P(
        "drive.force_ramp",
        "N/s",
        "float",
        positive(inf, True),
        inf,
        "ramp rate of the force set point (inf: a step)",
        runtime_writable=True,
    ),
    P(
        "drive.damping_constant",
        "N*s/m",
        "float",
        nonneg(),
        0.0,
        "total damping constant B_L of the speed controller",
        runtime_writable=True,
    ),
    P(
        "drive.damping_enabled",
        "",
        "bool",
        None,
        True,
        "speed controller (electronic damping) on",
        runtime_writable=True,
    ),
    P(
        "drive.integral_time",
        "s",
        "float",
        nonneg(),
        0.0,
        "I part of the speed controller (0: off; anti-windup by clamping)",
    ),
    P(
        "drive.encoder_resolution",
        "m",
        "float",
        nonneg(1e-3, True),
        1e-6,
        "quantisation of the measured position x_act (0: ideal)",
    ),
    P(
        "drive.speed_filter_time_constant",
        "s",
        "float",
        nonneg(1.0, True),
        0.5e-3,
        "first-order filter on the differenced position (0: none)",
    ),
    P(
        "drive.suppression_time_constant",
        "s",
        "float",
        nonneg(),
        2.0,
        "low-pass estimate of the retreat speed, subtracted (0: no suppression)",
    ),
    P(
        "drive.peak_force",
        "N",
        "float",
        positive(inf, True),
        inf,
        "per-drive peak force limit (inf: none)",
    ),
    P(
        "drive.continuous_force",
        "N",
        "float",
        positive(inf, True),
        inf,
        "per-drive continuous (thermal) force limit (inf: none)",
    ),
    P(
        "drive.thermal_time_constant",
        "s",
        "float",
        positive(),
        30.0,
        "time constant of the RMS-force estimate compared with the continuous limit",
    ),
    P(
        "drive.standstill_derating",
        "1",
        "float",
        positive(1.0, True),
        0.7,
        "fraction of the continuous force available near standstill (1: none)",
    ),
    P(
        "drive.standstill_speed",
        "m/s",
        "float",
        nonneg(),
        0.01,
        "below this speed magnitude the standstill derating applies",
    ),
    P(
        "drive.velocity_limit",
        "m/s",
        "float",
        positive(inf, True),
        inf,
        "speed limit of the slider under force control (MC_TorqueControl; inf: none)",
    ),
    P(
        "drive.current_loop_bandwidth",
        "Hz",
        "float",
        positive(inf, True),
        1000.0,
        "first-order lag from force command to motor force (inf: ideal)",
    ),
    P(
        "drive.computation_delay",
        "",
        "bool",
        None,
        True,
        "one controller sample of delay",
    ),
    P(
        "drive.force_ripple",
        "1",
        "float",
        nonneg(1.0),
        0.0,
        "relative amplitude of the cogging/ripple force",
    ),
    P(
        "drive.ripple_period",
        "m",
        "float",
        positive(),
        0.032,
        "spatial period (pole pitch) of the ripple",
    ),
    # -- drive: the kind and the conventional drives (crates/dynamics/src/drive) -----------
    P(
        "drive.type",
        "",
        "choice",
        None,
        "linear_motor",
        "feeding drive: the linear motor with electronic damping, or a conventional drive"
        " (its own moving mass, friction, play; damping fixed by its hardware)",
        choices=DRIVE_TYPES,
    ),
    P(
        "drive.moving_mass",
        "kg",
        "float",
        positive(),
        15.0,
        "moving mass of one drive between frame and slider (piston, rod and lever; nut)",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.backlash",
        "m",
        "float",
        nonneg(0.01, True),
        0.0,
        "play (dead zone) at `drive.backlash_place` when new",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.backlash_place",
        "",
        "choice",
        None,
        "drive_slider",
        "where the play sits: between moving mass and slider (spindle: spring package to"
        " slider), in the roll's bearing or lever (contact roll to slider; flanks C_S, b_S),"
        " or between spindle and nut (spindle only)",
        choices=BACKLASH_PLACES,
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.wear_rate",
        "m/h",
        "float",
        nonneg(1e-5, True),
        0.0,
        "growth of the play per operating hour (wear)",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.operating_hours",
        "h",
        "float",
        nonneg(2e5, True),
        0.0,
        "operating hours before the run: play = backlash + wear_rate × hours",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.contact_stiffness",
        "N/m",
        "float",
        positive(),
        1e8,
        "stiffness of the drive's links when closed (play flanks, thread, spring cage)",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.contact_damping",
        "N*s/m",
        "float",
        nonneg(),
        1e3,
        "damping of the drive's links when closed",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.coulomb_friction",
        "N",
        "float",
        nonneg(),
        0.0,
        "sliding (Coulomb) friction of the moving mass (seals, guides, nut)",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.breakaway_friction",
        "N",
        "float",
        nonneg(),
        0.0,
        "breakaway (static) friction, at least the Coulomb friction: stick below it",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.stribeck_velocity",
        "m/s",
        "float",
        positive(),
        5e-3,
        "speed over which friction falls from breakaway to Coulomb (Stribeck)",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P(
        "drive.viscous_friction",
        "N*s/m",
        "float",
        nonneg(),
        0.0,
        "viscous friction of the moving mass",
        kinds=CONVENTIONAL_DRIVES,
    ),
    P("drive.bore", "m", "float", positive(1.0, True), 0.1, "cylinder bore", kinds=CYLINDERS),
    P(
        "drive.rod",
        "m",
        "float",
        nonneg(1.0),
        0.025,
        "piston-rod diameter, below the bore (0: a bellows or plunger)",
        kinds=CYLINDERS,
    ),
    P("drive.stroke", "m", "float", positive(2.0, True), 0.1, "cylinder stroke", kinds=CYLINDERS),
    P(
        "drive.stroke_position",
        "m",
        "float",
        nonneg(2.0, True),
        0.05,
        "piston position in its stroke (from the A end) when unloaded, at most the stroke",
        kinds=CYLINDERS,
    ),
    P(
        "drive.dead_volume_a",
        "m^3",
        "float",
        positive(),
        5e-5,
        "dead volume of chamber A (pressing side: ports, hoses)",
        kinds=CYLINDERS,
    ),
    P(
        "drive.dead_volume_b",
        "m^3",
        "float",
        positive(),
        5e-5,
        "dead volume of chamber B (rod side)",
        kinds=CYLINDERS,
    ),
    P(
        "drive.back_pressure",
        "Pa",
        "float",
        positive(),
        101325.0,
        "absolute pressure chamber B is held at (ambient, tank)",
        kinds=CYLINDERS,
    ),
    P(
        "drive.polytropic_index",
        "1",
        "float",
        closed(1.0, 1.4),
        1.3,
        "polytropic index n of the air (1 isothermal, 1.4 adiabatic): stiffness n·p·A²/V",
        kinds=("pneumatic",),
    ),
    P(
        "drive.regulator_time_constant",
        "s",
        "float",
        positive(),
        0.05,
        "first-order time constant of the pressure regulator",
        kinds=("pneumatic",),
    ),
    P(
        "drive.regulator_conductance",
        "m^3/(s*Pa)",
        "float",
        nonneg(),
        5e-8,
        "volume flow per pressure difference from regulator into the chamber (0: closed)",
        kinds=("pneumatic",),
    ),
    P(
        "drive.damper_damping",
        "N*s/m",
        "float",
        nonneg(),
        0.0,
        "separate damper cylinder with orifice, linearised (0: none)",
        kinds=("pneumatic",),
    ),
    P(
        "drive.bulk_modulus",
        "Pa",
        "float",
        positive(),
        1.2e9,
        "effective bulk modulus of the oil (hoses included): stiffness β·A²/V",
        kinds=("hydraulic",),
    ),
    P(
        "drive.valve_time_constant",
        "s",
        "float",
        positive(),
        0.01,
        "first-order time constant of the proportional pressure valve",
        kinds=("hydraulic",),
    ),
    P(
        "drive.valve_conductance",
        "m^3/(s*Pa)",
        "float",
        nonneg(),
        1e-10,
        "volume flow per pressure difference from valve into the chamber (0: closed)",
        kinds=("hydraulic",),
    ),
    P(
        "drive.leakage",
        "m^3/(s*Pa)",
        "float",
        nonneg(),
        0.0,
        "internal leakage from chamber A to chamber B",
        kinds=("hydraulic",),
    ),
    P(
        "drive.cylinder_damping",
        "N*s/m",
        "float",
        nonneg(),
        0.0,
        "damping in the pressure cylinders (throttled ports, linearised)",
        kinds=("hydraulic",),
    ),
    P(
        "drive.spring_rate",
        "N/m",
        "float",
        positive(),
        2e5,
        "rate c_F of the spring package: force = pre-stress + c_F × compression",
        kinds=("spindle_spring",),
    ),
    P(
        "drive.spring_prestress",
        "N",
        "float",
        nonneg(),
        1000.0,
        "pre-stress F_0 of the spring package (per drive)",
        kinds=("spindle_spring",),
    ),
    P(
        "drive.spindle_time_constant",
        "s",
        "float",
        positive(),
        0.02,
        "first-order lag of the spindle's position loop",
        kinds=("spindle_spring",),
    ),
    # -- initial --------------------------------------------------------------------------
    P(
        "initial.equilibrium",
        "",
        "bool",
        None,
        True,
        "start in static equilibrium under the initial set points",
    ),
    # -- operation: the drive's state machine and scripted commands (docs/controller.md) --
    # Forces, force rates, gains and the mass are totals over the drives (as drive.force_set).
    P(
        "operation.initial_state",
        "",
        "choice",
        None,
        "pressing",
        "state the drives start in: pressing (the rolls touching), standstill or disabled (at"
        " operation.park_position, the nip open)",
        choices=("pressing", "standstill", "disabled"),
    ),
    P(
        "operation.force_ramp_down",
        "N/s",
        "float",
        positive(inf, True),
        None,
        "fall rate of the force set point (SetRampDown; drive.force_ramp is the rise rate,"
        " SetRampUp; default: drive.force_ramp); also the fade of the force into a position mode",
        runtime_writable=True,
    ),
    P(
        "operation.damping_ramp_up",
        "N*s/m/s",
        "float",
        positive(inf, True),
        inf,
        "rise rate of the damping constant (SetRampUp; inf: a step)",
        runtime_writable=True,
    ),
    P(
        "operation.damping_ramp_down",
        "N*s/m/s",
        "float",
        positive(inf, True),
        inf,
        "fall rate of the damping constant (SetRampDown; inf: a step)",
        runtime_writable=True,
    ),
    P(
        "operation.park_position",
        "m",
        "float",
        closed(-1000.0, 1000.0),
        0.05,
        "slider position x_act where Retract ends (0: the rolls just touch, unloaded)",
    ),
    P(
        "operation.approach_position",
        "m",
        "float",
        closed(-1000.0, 1000.0),
        -0.01,
        "end of the approach profile, beyond the expected contact (below park_position)",
    ),
    P(
        "operation.roll_change_position",
        "m",
        "float",
        closed(-1000.0, 1000.0),
        0.03,
        "where a roll change waits, in (approach_position, park_position]",
    ),
    P(
        "operation.roll_change_dwell",
        "s",
        "float",
        nonneg(),
        0.0,
        "wait at roll_change_position before approaching the new mill roll",
    ),
    P(
        "operation.contact_position",
        "m",
        "float",
        Range(-inf, inf, True, False),
        -inf,
        "contact from position: x_act at or below it ends the approach (-inf: off)",
    ),
    P(
        "operation.contact_force",
        "N",
        "float",
        positive(inf, True),
        1000.0,
        "contact from force: the position loop pushing with at least this ends the approach"
        " (inf: off; above the accelerating force the feed-forward leaves to the loop)",
    ),
    P(
        "operation.approach_speed",
        "m/s",
        "float",
        positive(1000.0, True),
        0.01,
        "speed limit of the approach profile: the speed at touch-down",
    ),
    P(
        "operation.max_speed",
        "m/s",
        "float",
        positive(1000.0, True),
        0.1,
        "speed limit of the retract and roll-change profiles",
    ),
    P(
        "operation.max_acceleration",
        "m/s^2",
        "float",
        closed(1e-6, 1e6),
        0.5,
        "acceleration limit of the position profiles",
    ),
    P(
        "operation.max_jerk",
        "m/s^3",
        "float",
        closed(1e-6, 1e9),
        5.0,
        "jerk limit of the position profiles",
    ),
    P(
        "operation.position_gain",
        "N/m",
        "float",
        nonneg(),
        1e6,
        "position gain of the position loop (approach, retract, roll change, standstill)",
    ),
    P(
        "operation.velocity_gain",
        "N*s/m",
        "float",
        nonneg(),
        5e4,
        "speed gain of the position loop",
    ),
    P(
        "operation.feedforward_mass",
        "kg",
        "float",
        nonneg(),
        0.0,
        "moving mass of the acceleration feed-forward (slider + contact roll; 0: none)",
    ),
    P(
        "operation.following_error_limit",
        "m",
        "float",
        positive(inf, True),
        inf,
        "fault: |x_act - x_ref| above it in a position mode (torque off; inf: off)",
    ),
    P(
        "operation.encoder_jump_limit",
        "m",
        "float",
        positive(inf, True),
        inf,
        "fault: the encoder changing more than this in one sample (torque off; inf: off)",
    ),
    P(
        "operation.encoder_frozen_time",
        "s",
        "float",
        positive(inf, True),
        inf,
        "fault: the encoder standing still this long while the profile moves (torque off)",
    ),
    P(
        "operation.force_limit_time",
        "s",
        "float",
        positive(inf, True),
        inf,
        "fault: the force at its limit longer than this while pressing (retract; inf: off)",
    ),
    P(
        "operation.bounce_speed",
        "m/s",
        "float",
        positive(inf, True),
        inf,
        "fault: diff_speed away from the mill roll above it while pressing (hold force)",
    ),
    P(
        "operation.watchdog_time",
        "s",
        "float",
        positive(inf, True),
        inf,
        "fault: set points not refreshed for this long while pressing (hold force; the"
        " twin's writers, a scenario is always fresh)",
    ),
    P("command.time", "s", "float", ANY, REQUIRED, "time of the command"),
    P(
        "command.command",
        "",
        "choice",
        None,
        REQUIRED,
        "command to the drives' state machines",
        choices=("enable", "disable", "approach", "retract", "roll_change", "acknowledge"),
    ),
    # -- distributed (issue 11, docs/distributed.md) ----------------------------------------
    P("distributed.nodes", "1", "int", closed(3, 401), 51, "nodes per roll along the width"),
    P(
        "distributed.drives",
        "",
        "choice",
        None,
        "independent",
        "independent: one controller per end (the paper); coupled: common mode + rocking",
        choices=("independent", "coupled"),
    ),
    P(
        "distributed.rocking_damping",
        "N*s/m",
        "float",
        nonneg(),
        0.0,
        "coupled drives: damping of the rocking mode, on the half difference of the encoders",
    ),
    P(
        "distributed.rocking_stiffness",
        "N/m",
        "float",
        nonneg(),
        0.0,
        "coupled drives: parallel-keeping stiffness on the half difference of the encoders",
    ),
    P(
        "distributed.cutoff_frequency",
        "Hz",
        "float",
        positive(1e5, True),
        300.0,
        "bending modes of each roll kept up to here in the reduced model",
    ),
    P(
        "distributed.basis_tolerance",
        "1",
        "float",
        closed(0.0, 1.0),
        0.05,
        "reduced basis rebuilt when the wound roll's mass per length or film stiffness has "
        "moved by this fraction since it was built (0: never)",
    ),
    P(
        "distributed.excitation_positions",
        "m",
        "float_list",
        nonneg(),
        None,
        "position y of each excitation along the width, one per excitation (default middle)",
    ),
    P(
        "distributed.excitation_widths",
        "m",
        "float_list",
        nonneg(),
        None,
        "width of each surface excitation's band around its position (0: the whole width)",
    ),
    P(
        "distributed.roll.bearing_stiffness",
        "N/m",
        "float",
        positive(),
        None,
        "per journal: mill roll to ground, contact roll to its slider (default plant's / 2)",
    ),
    P(
        "distributed.roll.bearing_damping",
        "N*s/m",
        "float",
        nonneg(),
        None,
        "per journal, its damping (default the plant's mill_roll_/slider_damping / 2)",
    ),
    P(
        "distributed.roll.damping_ratio",
        "1",
        "float",
        nonneg(1.0),
        0.0,
        "modal damping ratio of the roll's own bending modes",
    ),
    P(
        "distributed.segment.start",
        "m",
        "float",
        nonneg(),
        REQUIRED,
        "start y of a `segments` entry (from the tending side, y = 0)",
    ),
    P("distributed.segment.end", "m", "float", positive(), REQUIRED, "end y, at most the width"),
    P("distributed.segment.outer_radius", "m", "float", positive(2.0), REQUIRED, "tube radius"),
    P("distributed.segment.inner_radius", "m", "float", nonneg(2.0), 0.0, "bore radius"),
    P(
        "distributed.segment.youngs_modulus",
        "Pa",
        "float",
        positive(),
        2.1e11,
        "Young's modulus of the segment (steel)",
    ),
    P("distributed.segment.density", "kg/m^3", "float", positive(), 7850.0, "density (steel)"),
    P(
        "distributed.segment.added_mass_per_length",
        "kg/m",
        "float",
        nonneg(),
        0.0,
        "mass per length beyond the tube's own (covers, inner parts)",
    ),
    P(
        "distributed.shaft.bearings",
        "m",
        "float_list",
        nonneg(),
        REQUIRED,
        "positions y of the inner bearings between shell and shaft (low-bending roll)",
    ),
    P(
        "distributed.shaft.bearing_stiffness",
        "N/m",
        "float",
        positive(),
        REQUIRED,
        "stiffness of each inner bearing",
    ),
    P("distributed.shaft.bearing_damping", "N*s/m", "float", nonneg(), 0.0, "its damping"),
    P(
        "distributed.profile.taper",
        "m",
        "float",
        Range(-0.1, 0.1, False, False),
        0.0,
        "wound-roll radius drive side minus tending side (linear)",
    ),
    P(
        "distributed.profile.crown",
        "m",
        "float",
        Range(-0.1, 0.1, False, False),
        0.0,
        "middle above the edges, parabolic (negative: raised edges)",
    ),
    P(
        "distributed.profile.edge_drop",
        "m",
        "float",
        Range(-0.1, 0.1, False, False),
        0.0,
        "both edges lower by this, back to 0 linearly over `edge_drop_length`",
    ),
    P("distributed.profile.edge_drop_length", "m", "float", nonneg(), 0.0, "length of it"),
    P(
        "distributed.profile.thickness_variation",
        "1",
        "float_list",
        Range(-0.5, 0.5, False, False),
        None,
        "gauge bands: relative film-thickness deviation per node (the wound depth grows by it)",
    ),
    P(
        "distributed.profile.bump_height",
        "m",
        "float",
        Range(-0.1, 0.1, False, False),
        0.0,
        "a local bump (raised cosine): its height",
    ),
    P("distributed.profile.bump_position", "m", "float", nonneg(), 0.0, "bump centre y"),
    P("distributed.profile.bump_width", "m", "float", nonneg(), 0.0, "bump full width"),
    P(
        "distributed.profile.rotating",
        "",
        "bool",
        None,
        False,
        "the bump turns with the wound roll: in the nip once per revolution",
    ),
    P(
        "distributed.profile.bump_arc_length",
        "m",
        "float",
        nonneg(),
        0.0,
        "rotating bump: its length around the circumference (raised cosine)",
    ),
    # -- excitation -----------------------------------------------------------------------
    P(
        "excitation.kind",
        "",
        "choice",
        None,
        REQUIRED,
        "signal shape",
        choices=EXCITATION_KINDS,
        kinds=_EXC_COMMON,
    ),
    P(
        "excitation.target",
        "",
        "choice",
        None,
        "contact_roll",
        "mass the force acts on, or `surface` (film_stack, runout: always `surface`; "
        "unbalance: the roll it sits on, `mill_roll` (default) or `contact_roll`)",
        choices=TARGETS,
        kinds=_EXC_COMMON,
    ),
    P(
        "excitation.start",
        "s",
        "float",
        ANY,
        0.0,
        "time the excitation starts",
        kinds=_EXC_COMMON,
    ),
    P(
        "excitation.stop",
        "s",
        "float",
        nonneg(inf, True),
        inf,
        "time the excitation stops (finite for sweep)",
        kinds=tuple(k for k in EXCITATION_KINDS if k != "impulse"),
    ),
    P(
        "excitation.amplitude",
        "N|m",
        "float",
        ANY,
        REQUIRED,
        "amplitude, N on a mass or m on the surface (noise: RMS value, >= 0)",
        kinds=_AMPLITUDE_KINDS,
        required_for=_AMPLITUDE_KINDS,
    ),
    P(
        "excitation.frequency",
        "Hz",
        "float",
        positive(),
        REQUIRED,
        "frequency",
        kinds=("sine", "rectangle", "triangle"),
        required_for=("sine", "rectangle", "triangle"),
    ),
    P(
        "excitation.phase",
        "rad",
        "float",
        ANY,
        0.0,
        "phase (unbalance: of the heavy spot against the roll angle θ)",
        kinds=("sine", "unbalance"),
    ),
    P(
        "excitation.fade_in",
        "s",
        "float",
        nonneg(),
        0.0,
        "time over which the amplitude fades in from the start (raised cosine; 0: switched "
        "on at once): a persistent disturbance without the switch-on transient",
        kinds=("sine",),
    ),
    P(
        "excitation.duty",
        "1",
        "float",
        Range(0.0, 1.0, False, False),
        0.5,
        "fraction of the period at +amplitude",
        kinds=("rectangle",),
    ),
    P(
        "excitation.f_start",
        "Hz",
        "float",
        positive(),
        REQUIRED,
        "sweep frequency at `start`",
        kinds=("sweep",),
        required_for=("sweep",),
    ),
    P(
        "excitation.f_stop",
        "Hz",
        "float",
        positive(),
        REQUIRED,
        "sweep frequency at `stop`",
        kinds=("sweep",),
        required_for=("sweep",),
    ),
    P(
        "excitation.law",
        "",
        "choice",
        None,
        "linear",
        "sweep law of the frequency over time",
        choices=("linear", "log"),
        kinds=("sweep",),
    ),
    P(
        "excitation.frequencies",
        "Hz",
        "float_list",
        positive(),
        REQUIRED,
        "frequencies of the components",
        kinds=("multisine",),
        required_for=("multisine",),
    ),
    P(
        "excitation.amplitudes",
        "N|m",
        "float_list",
        ANY,
        REQUIRED,
        "amplitudes of the components, as many as frequencies",
        kinds=("multisine",),
        required_for=("multisine",),
    ),
    P(
        "excitation.phases",
        "rad",
        "float_list",
        ANY,
        None,
        "phases of the components (default: all 0)",
        kinds=("multisine",),
    ),
    P(
        "excitation.band",
        "Hz",
        "band",
        positive(),
        REQUIRED,
        "[f_lo, f_hi] of the band-limited Gaussian noise",
        kinds=("noise",),
        required_for=("noise",),
    ),
    P(
        "excitation.seed",
        "1",
        "int",
        closed(0, 2**63 - 1),
        0,
        "seed of the noise generator (reproducible)",
        kinds=("noise",),
    ),
    P(
        "excitation.impulse",
        "N*s|m*s",
        "float",
        ANY,
        REQUIRED,
        "area of the impulse, N·s on a mass (m·s on the surface)",
        kinds=("impulse",),
        required_for=("impulse",),
    ),
    P(
        "excitation.duration",
        "s",
        "float",
        positive(),
        None,
        "width of the impulse rectangle (default: one controller sample)",
        kinds=("impulse",),
    ),
    P(
        "excitation.height",
        "m",
        "float",
        positive(),
        REQUIRED,
        "height of the film-stack bump",
        kinds=("film_stack",),
        required_for=("film_stack",),
    ),
    P(
        "excitation.arc_length",
        "m",
        "float",
        positive(),
        REQUIRED,
        "arc length of the film-stack bump on the roll surface",
        kinds=("film_stack",),
        required_for=("film_stack",),
    ),
    P(
        "excitation.harmonic",
        "1",
        "int",
        closed(1, 1000),
        1,
        "order of the runout per revolution: amplitude·sin(harmonic·θ)",
        kinds=("runout",),
    ),
    P(
        "excitation.unbalance",
        "kg*m",
        "float",
        nonneg(),
        REQUIRED,
        "mass unbalance m·e of the roll: force m·e·ω²·sin(θ + phase), ω = v/R of that roll "
        "(the wound roll's R_W grows over the winding)",
        kinds=("unbalance",),
        required_for=("unbalance",),
    ),
    # -- schedule -------------------------------------------------------------------------
    P("schedule.time", "s", "float", ANY, REQUIRED, "time of the set-point change"),
    P(
        "schedule.force_set",
        "N",
        "float",
        nonneg(),
        None,
        "new total force set point",
        runtime_writable=True,
    ),
    P(
        "schedule.damping_constant",
        "N*s/m",
        "float",
        nonneg(),
        None,
        "new total damping constant B_L",
        runtime_writable=True,
    ),
    P(
        "schedule.damping_enabled",
        "",
        "bool",
        None,
        None,
        "switch the electronic damping on or off",
        runtime_writable=True,
    ),
    P(
        "schedule.acknowledge",
        "",
        "bool",
        None,
        None,
        "true: acknowledge the drives' error state (a trip; they press again from there)",
        runtime_writable=True,
    ),
)

_BY_NAME = {p.name: p for p in PARAMETERS}
if len(_BY_NAME) != len(PARAMETERS):  # pragma: no cover - guards the table itself
    raise RuntimeError("duplicate parameter names in PARAMETERS")


def parameter(name: str) -> Parameter:
    """The record of a dotted parameter name.

    Raises
    ------
    KeyError
        If there is no such parameter.
    """
    return _BY_NAME[name]


def section_parameters(section: str) -> tuple[Parameter, ...]:
    """Records of one table, in table order (``""`` for the top level)."""
    return tuple(p for p in PARAMETERS if p.section == section)


def excitation_parameters(kind: str) -> tuple[Parameter, ...]:
    """Records that an excitation of ``kind`` accepts."""
    return tuple(p for p in section_parameters("excitation") if kind in p.kinds)


def runtime_writable() -> tuple[Parameter, ...]:
    """Records of the ``drive`` parameters an operator may change while running."""
    return tuple(p for p in section_parameters("drive") if p.runtime_writable)


# -- the generated reference --------------------------------------------------------------

_UNIT_DISPLAY = {
    "kg*m": "kg·m",
    "N*s/m": "N·s/m",
    "N*s|m*s": "N·s or m·s",
    "N|m": "N or m",
    "kg/m^3": "kg/m³",
    "N*s/m/s": "(N·s/m)/s",
    "m/s^2": "m/s²",
    "m/s^3": "m/s³",
}


def display_unit(unit: str) -> str:
    """Unit as written in docs and reports (``"N*s/m"`` -> ``"N·s/m"``)."""
    return _UNIT_DISPLAY.get(unit, unit)


def _display_default(p: Parameter) -> str:
    d = p.default
    if d is REQUIRED:
        return "required"
    if d is None:
        return "—"
    if isinstance(d, bool):
        return "true" if d else "false"
    if isinstance(d, str):
        return f'"{d}"' if d else '""'
    if isinstance(d, (tuple, list)):
        return "[]"
    if isinstance(d, float):
        if math.isinf(d):
            return "inf"
        return f"{d:g}"
    return str(d)


def _display_range(p: Parameter) -> str:
    if p.choices:
        return ", ".join(f"`{c}`" for c in p.choices)
    if p.kind == "bool":
        return "true, false"
    if p.range is None:
        return ""
    return str(p.range)


_SECTION_TITLES = {
    "": "Top level",
    "time": "`[time]`",
    "record": "`[record]`",
    "winding": "`[winding]`",
    "nip": "`[nip]` (look-up tables over the wound-roll radius)",
    "plant": "`[plant]` (lumped model, paper Fig. 9)",
    "drive": "`[drive]` (totals on the contact roll, shared by `count` drives)",
    "initial": "`[initial]`",
    "excitation": "`[[excitation]]`",
    "schedule": "`[[schedule]]`",
    "operation": "`[operation]` (the drive's state machine, docs/controller.md; forces, rates,"
    " gains and mass are totals)",
    "command": "`[[command]]` (commands to the drives over time)",
    "distributed": "`[distributed]` (model = distributed, docs/distributed.md)",
    "distributed.roll": "`[distributed.contact_roll]`, `[distributed.mill_roll]`",
    "distributed.segment": "`[[distributed.<roll>.segments]]` (and `distributed.shaft.segments`)",
    "distributed.shaft": "`[distributed.shaft]` (inner shaft of a low-bending contact roll)",
    "distributed.profile": "`[distributed.profile]` (wound-roll surface along the width)",
}


def parameters_markdown() -> str:
    """The reference table of all scenario parameters, as Markdown.

    ``docs/parameters.md`` is this text; a test keeps them equal. Regenerate with
    ``python -c "import contactroll.parameters as p; print(p.parameters_markdown(), end='')"
    > docs/parameters.md``.

    Returns
    -------
    str
        The Markdown document, ending in a newline.
    """
    lines = [
        "# Scenario parameters",
        "",
        "<!-- Generated from python/contactroll/parameters.py by parameters_markdown(). "
        "Do not edit. -->",
        "",
        "Every quantity is a plain number in the SI unit shown or a unit string parsed by pint "
        '(`"3 kN"`, `"500 m/min"`). Ranges: `[` `]` include the end, `(` `)` exclude it; '
        "`inf` is accepted only where the range includes it. *Run time*: an operator may change "
        "the value while the drive runs (schedule, OPC UA, HMI). See docs/scenario-format.md "
        "for the meaning of each table.",
        "",
    ]
    for section in SECTIONS:
        params = section_parameters(section)
        lines.append(f"## {_SECTION_TITLES[section]}")
        lines.append("")
        if section == "excitation":
            lines += ["| key | SI unit | range | default | kinds | run time | meaning |"]
            lines += ["|---|---|---|---|---|---|---|"]
        else:
            lines += ["| key | SI unit | range | default | run time | meaning |"]
            lines += ["|---|---|---|---|---|---|"]
        for p in params:
            cells = [
                f"`{p.name}`",
                display_unit(p.unit) if p.unit else "",
                _display_range(p),
                _display_default(p),
            ]
            if section == "excitation":
                if p.kinds == EXCITATION_KINDS:
                    kinds = "all"
                else:
                    kinds = ", ".join(f"{k}{'*' if k in p.required_for else ''}" for k in p.kinds)
                cells.append(kinds)
                if p.required_for:
                    cells[3] = "required*" if p.default is REQUIRED else cells[3]
            cells.append("yes" if p.runtime_writable else "")
            description = p.description
            if section == "drive" and p.kinds:
                description += f" (`{'`, `'.join(p.kinds)}`)"
            cells.append(description.replace("|", "\\|"))
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        if section == "excitation":
            lines.append("\\* required for that kind.")
            lines.append("")
    return "\n".join(lines)
