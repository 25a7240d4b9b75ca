//! The `distributed` section of the core config (docs/distributed.md): beam sections of both
//! rolls, the contact roll's optional inner shaft, the surface profile of the wound roll and
//! how the two drives work together. Python names and checks the fields first; `validate`
//! guards the core on its own.

use serde::Deserialize;

use super::section::Segment;
use crate::error::CoreError;

/// Default node count per roll (the paper's reduced models have about 50 nodes; an odd count
/// puts a node in the middle, where the paper excites).
pub const DEFAULT_NODES: usize = 51;

fn d_nodes() -> usize {
    DEFAULT_NODES
}
fn d_cutoff() -> f64 {
    300.0
}
/// Relative change of the wound roll's mass per length or film stiffness past which the
/// reduced basis is rebuilt (docs/distributed.md, "Speed").
pub const DEFAULT_BASIS_TOLERANCE: f64 = 0.05;
fn d_basis_tolerance() -> f64 {
    DEFAULT_BASIS_TOLERANCE
}

/// A table that may be given as `null`: its defaults.
fn null_is_default<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ProfileConfig, D::Error> {
    Ok(Option::<ProfileConfig>::deserialize(d)?.unwrap_or_default())
}

/// A list that may be given as `null` (Python's "not given"): empty.
fn null_is_empty<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Option::<Vec<f64>>::deserialize(d)?.unwrap_or_default())
}

/// How the two drives act together.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Coupling {
    /// One controller per end, each with its own encoder (the paper's arrangement).
    #[default]
    Independent,
    /// A common-mode controller on the mean position (pressing force, damping) and a
    /// differential one on the half difference (rocking damping, parallel-keeping stiffness).
    Coupled,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollConfig {
    pub segments: Vec<Segment>,
    /// Per journal (N/m, N·s/m): the mill roll's bearings to ground (default half of
    /// `plant.mill_roll_stiffness` / `_damping`), the contact roll's journals to their
    /// sliders (default half of `plant.slider_stiffness` / `_damping`).
    #[serde(default)]
    pub bearing_stiffness: Option<f64>,
    #[serde(default)]
    pub bearing_damping: Option<f64>,
    /// Modal damping ratio of the roll's own bending modes.
    #[serde(default)]
    pub damping_ratio: f64,
}

/// The inner shaft of a "low bending" contact roll: the shell (`contact_roll`) carries the
/// contact line and sits on the shaft through inner bearings; the shaft's ends are the journals.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShaftConfig {
    pub segments: Vec<Segment>,
    /// Positions y (m) of the inner bearings.
    pub bearings: Vec<f64>,
    pub bearing_stiffness: f64,
    #[serde(default)]
    pub bearing_damping: f64,
}

/// Deviation of the wound-roll surface from the cylinder along the width (m, toward the
/// contact roll: adds to the penetration).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileConfig {
    /// Drive side minus tending side, linear: u = taper·(y/W − 1/2).
    #[serde(default)]
    pub taper: f64,
    /// Middle above the edges, parabolic: u = crown·(1 − (2y/W − 1)²).
    #[serde(default)]
    pub crown: f64,
    /// Both edges lower by `edge_drop` at the edge, linearly back to 0 over `edge_drop_length`.
    #[serde(default)]
    pub edge_drop: f64,
    #[serde(default)]
    pub edge_drop_length: f64,
    /// Relative film-thickness deviation per node (gauge bands): the wound depth
    /// R_W − R_core grows by that fraction there. Empty, or one value per node.
    #[serde(default, deserialize_with = "null_is_empty")]
    pub thickness_variation: Vec<f64>,
    /// A local bump: height (m), centre and full width (m) of a raised cosine.
    #[serde(default)]
    pub bump_height: f64,
    #[serde(default)]
    pub bump_position: f64,
    #[serde(default)]
    pub bump_width: f64,
    /// The bump turns with the wound roll: it is in the nip once per revolution, over
    /// `bump_arc_length` (m) of the circumference, raised-cosine shaped as a `film_stack`
    /// (there where the wound roll's angle on the winding clock is a multiple of 2π).
    #[serde(default)]
    pub rotating: bool,
    #[serde(default)]
    pub bump_arc_length: f64,
}

impl ProfileConfig {
    /// The bump's height (m) at y along the width (a raised cosine over `bump_width`).
    pub fn bump_at(&self, y: f64) -> f64 {
        if self.bump_height == 0.0 || self.bump_width <= 0.0 {
            return 0.0;
        }
        let s = (y - self.bump_position) / self.bump_width;
        if s.abs() < 0.5 {
            self.bump_height * 0.5 * (1.0 + (2.0 * core::f64::consts::PI * s).cos())
        } else {
            0.0
        }
    }

    /// Surface deviation (m) at y for a roll of width `w` wound to the depth `depth` (m).
    /// `thickness_variation` is read at the node `node`, if given.
    pub fn at(&self, y: f64, w: f64, depth: f64, node: Option<usize>) -> f64 {
        let xi = 2.0 * y / w - 1.0;
        let mut u = self.taper * (y / w - 0.5) + self.crown * (1.0 - xi * xi);
        if self.edge_drop != 0.0 && self.edge_drop_length > 0.0 {
            let d = y.min(w - y);
            if d < self.edge_drop_length {
                u -= self.edge_drop * (1.0 - d / self.edge_drop_length);
            }
        }
        if !self.rotating {
            u += self.bump_at(y);
        }
        if let Some(v) = node.and_then(|i| self.thickness_variation.get(i)) {
            u += v * depth;
        }
        u
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributedConfig {
    #[serde(default = "d_nodes")]
    pub nodes: usize,
    pub contact_roll: RollConfig,
    pub mill_roll: RollConfig,
    #[serde(default)]
    pub shaft: Option<ShaftConfig>,
    #[serde(default, deserialize_with = "null_is_default")]
    pub profile: ProfileConfig,
    #[serde(default)]
    pub drives: Coupling,
    /// Coupled drives: differential (rocking) damping (N·s/m, on the half difference of
    /// the encoder positions) and parallel-keeping stiffness (N/m on the same coordinate).
    #[serde(default)]
    pub rocking_damping: f64,
    #[serde(default)]
    pub rocking_stiffness: f64,
    /// Position y (m) of each excitation (one per `excitation` entry; default the middle).
    #[serde(default, deserialize_with = "null_is_empty")]
    pub excitation_positions: Vec<f64>,
    /// Width (m) of each surface excitation along the width, centred at its position: a film
    /// stack or a bump on a band of the wound roll, turning with it (one per `excitation`;
    /// empty or 0: the whole width).
    #[serde(default, deserialize_with = "null_is_empty")]
    pub excitation_widths: Vec<f64>,
    /// Bending modes of each roll kept up to this frequency (Hz) in the reduced model.
    #[serde(default = "d_cutoff")]
    pub cutoff_frequency: f64,
    /// The reduced basis (modes and static corrections) is rebuilt for the winder of the
    /// sample when the wound roll's mass per length or film stiffness has moved by more than
    /// this fraction since it was built; 0: never (the basis of `time.start`).
    #[serde(default = "d_basis_tolerance")]
    pub basis_tolerance: f64,
}

fn check(ok: bool, field: &str, value: f64, range: &str) -> Result<(), CoreError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(CoreError::Config(format!(
            "distributed.{field}: {value} is outside the allowed range {range}"
        )))
    }
}

fn segments(name: &str, s: &[Segment], width: f64) -> Result<(), CoreError> {
    check(
        !s.is_empty(),
        &format!("{name}.segments"),
        0.0,
        "at least one segment",
    )?;
    for (i, g) in s.iter().enumerate() {
        let f = |k: &str| format!("{name}.segments[{i}].{k}");
        let inside = format!("[0, {width}] m (the width)");
        check(
            (0.0..width).contains(&g.start),
            &f("start"),
            g.start,
            &inside,
        )?;
        check(
            g.end > g.start && g.end <= width * (1.0 + 1e-12),
            &f("end"),
            g.end,
            &format!("(start, {width}] m (the width)"),
        )?;
        check(
            g.outer_radius > 0.0 && g.outer_radius < 2.0,
            &f("outer_radius"),
            g.outer_radius,
            "(0, 2) m",
        )?;
        check(
            g.inner_radius >= 0.0 && g.inner_radius < g.outer_radius,
            &f("inner_radius"),
            g.inner_radius,
            "[0, outer_radius) m",
        )?;
        check(
            g.youngs_modulus > 0.0 && g.youngs_modulus.is_finite(),
            &f("youngs_modulus"),
            g.youngs_modulus,
            "(0, inf) Pa",
        )?;
        check(
            g.density > 0.0 && g.density.is_finite(),
            &f("density"),
            g.density,
            "(0, inf) kg/m^3",
        )?;
        check(
            g.added_mass_per_length >= 0.0 && g.added_mass_per_length.is_finite(),
            &f("added_mass_per_length"),
            g.added_mass_per_length,
            "[0, inf) kg/m",
        )?;
    }
    Ok(())
}

fn roll(name: &str, r: &RollConfig, width: f64) -> Result<(), CoreError> {
    segments(name, &r.segments, width)?;
    for (k, v) in [
        ("bearing_stiffness", r.bearing_stiffness),
        ("bearing_damping", r.bearing_damping),
    ] {
        if let Some(v) = v {
            let ok = v.is_finite() && (v > 0.0 || (k == "bearing_damping" && v == 0.0));
            check(ok, &format!("{name}.{k}"), v, "(0, inf)")?;
        }
    }
    check(
        (0.0..1.0).contains(&r.damping_ratio),
        &format!("{name}.damping_ratio"),
        r.damping_ratio,
        "[0, 1)",
    )
}

impl DistributedConfig {
    /// Check against the roll width `width` (m) and the number of excitations.
    pub fn validate(&self, width: f64, excitations: usize) -> Result<(), CoreError> {
        check(
            (3..=401).contains(&self.nodes),
            "nodes",
            self.nodes as f64,
            "[3, 401]",
        )?;
        roll("contact_roll", &self.contact_roll, width)?;
        roll("mill_roll", &self.mill_roll, width)?;
        if let Some(s) = &self.shaft {
            segments("shaft", &s.segments, width)?;
            check(
                !s.bearings.is_empty(),
                "shaft.bearings",
                0.0,
                "at least one inner bearing",
            )?;
            let (lo, hi) = self
                .contact_roll
                .segments
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), g| {
                    (lo.min(g.start), hi.max(g.end))
                });
            for (i, &y) in s.bearings.iter().enumerate() {
                check(
                    y >= lo && y <= hi,
                    &format!("shaft.bearings[{i}]"),
                    y,
                    &format!("[{lo}, {hi}] m (inside the shell)"),
                )?;
            }
            check(
                s.bearing_stiffness > 0.0 && s.bearing_stiffness.is_finite(),
                "shaft.bearing_stiffness",
                s.bearing_stiffness,
                "(0, inf) N/m",
            )?;
            check(
                s.bearing_damping >= 0.0 && s.bearing_damping.is_finite(),
                "shaft.bearing_damping",
                s.bearing_damping,
                "[0, inf) N*s/m",
            )?;
        }
        let p = &self.profile;
        check(
            p.thickness_variation.is_empty() || p.thickness_variation.len() == self.nodes,
            "profile.thickness_variation",
            p.thickness_variation.len() as f64,
            &format!("empty or one value per node ({})", self.nodes),
        )?;
        for (k, v) in [
            ("taper", p.taper),
            ("crown", p.crown),
            ("edge_drop", p.edge_drop),
            ("bump_height", p.bump_height),
        ] {
            check(v.abs() < 0.1, &format!("profile.{k}"), v, "(-0.1, 0.1) m")?;
        }
        check(
            (0.0..=width / 2.0).contains(&p.edge_drop_length),
            "profile.edge_drop_length",
            p.edge_drop_length,
            &format!("[0, {}] m (half the width)", width / 2.0),
        )?;
        check(
            (0.0..=width).contains(&p.bump_position),
            "profile.bump_position",
            p.bump_position,
            &format!("[0, {width}] m (the width)"),
        )?;
        check(
            (0.0..=width).contains(&p.bump_width),
            "profile.bump_width",
            p.bump_width,
            &format!("[0, {width}] m"),
        )?;
        if p.rotating {
            // A turning bump needs a shape: along the width and around the roll.
            check(
                p.bump_height != 0.0,
                "profile.bump_height",
                p.bump_height,
                "(-0.1, 0) or (0, 0.1) m (profile.rotating needs a bump)",
            )?;
            check(
                p.bump_width > 0.0,
                "profile.bump_width",
                p.bump_width,
                &format!("(0, {width}] m (profile.rotating needs a bump)"),
            )?;
            check(
                p.bump_arc_length > 0.0 && p.bump_arc_length.is_finite(),
                "profile.bump_arc_length",
                p.bump_arc_length,
                "(0, inf) m (its length around the roll, profile.rotating)",
            )?;
        }
        check(
            p.bump_arc_length >= 0.0 && p.bump_arc_length.is_finite(),
            "profile.bump_arc_length",
            p.bump_arc_length,
            "[0, inf) m",
        )?;
        for &v in &p.thickness_variation {
            check(
                v.abs() < 0.5,
                "profile.thickness_variation",
                v,
                "(-0.5, 0.5)",
            )?;
        }
        check(
            self.excitation_positions.is_empty() || self.excitation_positions.len() == excitations,
            "excitation_positions",
            self.excitation_positions.len() as f64,
            &format!("empty or one per excitation ({excitations})"),
        )?;
        for (i, &y) in self.excitation_positions.iter().enumerate() {
            check(
                (0.0..=width).contains(&y),
                &format!("excitation_positions[{i}]"),
                y,
                &format!("[0, {width}] m (the width)"),
            )?;
        }
        check(
            self.excitation_widths.is_empty() || self.excitation_widths.len() == excitations,
            "excitation_widths",
            self.excitation_widths.len() as f64,
            &format!("empty or one per excitation ({excitations})"),
        )?;
        for (i, &w) in self.excitation_widths.iter().enumerate() {
            check(
                (0.0..=width).contains(&w),
                &format!("excitation_widths[{i}]"),
                w,
                &format!("[0, {width}] m (the width)"),
            )?;
        }
        check(
            self.rocking_damping >= 0.0 && self.rocking_damping.is_finite(),
            "rocking_damping",
            self.rocking_damping,
            "[0, inf) N*s/m",
        )?;
        check(
            self.rocking_stiffness >= 0.0 && self.rocking_stiffness.is_finite(),
            "rocking_stiffness",
            self.rocking_stiffness,
            "[0, inf) N/m",
        )?;
        check(
            (0.0..=1.0).contains(&self.basis_tolerance),
            "basis_tolerance",
            self.basis_tolerance,
            "[0, 1] (0: never rebuilt)",
        )?;
        check(
            self.cutoff_frequency > 0.0 && self.cutoff_frequency <= 1e5,
            "cutoff_frequency",
            self.cutoff_frequency,
            "(0, 1e5] Hz",
        )
    }
}
