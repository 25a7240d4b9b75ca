//! The lumped winder model (paper Fig. 9).
//!
//! Masses M_W (mill roll + wound roll, growing), M_CW (contact roll), M_S (slider incl. motor
//! primary), M_P (C-frame); C_W/b_W mill roll to ground, C_CW/b_CW the unilateral nip,
//! C_S/b_S slider to contact roll, C_P/b_P C-frame to ground. The motor force F_mot acts between
//! M_P and M_S: it pushes the slider toward the mill roll (−z) and the frame away (+z).
//!
//! Coordinates: displacements along z (mill-roll centre → contact-roll centre) from the
//! unloaded configuration at `t0`, where the rolls just touch. Penetration
//! `delta = (R_W(t) − R_W(t0)) + u_surface + x_w − x_cw`.
//!
//! State: `[x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p, f_1, f_2, x_d, v_d, d_a, d_b, d_s]`,
//! `f_i` the force of linear motor i after its current loop (first-order lag of the held
//! command), then the states of a conventional drive (`crate::drive`; 0 for the linear motor).

use crate::config::{Config, Target};
use crate::contact::nip_force;
use crate::drive::{backlash, Drive, Place, DA, DS, N_DRIVE_STATES, VD, XD};
use crate::excitation::Excitation;
use crate::lut::Table;
use crate::stepper::System;
use crate::winding::Winding;

pub const N_STATE: usize = 10 + N_DRIVE_STATES;
pub type State = [f64; N_STATE];

pub const XW: usize = 0;
pub const XCW: usize = 1;
pub const XS: usize = 2;
pub const XP: usize = 3;
pub const VW: usize = 4;
pub const VCW: usize = 5;
pub const VS: usize = 6;
pub const VP: usize = 7;
pub const F1: usize = 8;

/// Forces of the excitations at one instant.
#[derive(Clone, Copy, Debug, Default)]
pub struct ExcitationValues {
    /// Force on mill roll, contact roll, slider, frame (N).
    pub force: [f64; 4],
    /// Surface displacement (m) and its rate (m/s).
    pub surface: f64,
    pub surface_rate: f64,
}

/// One segment of the nip tables: radii x0 < x1, their difference, and per table (stiffness,
/// damping) the value at x0 and the change to x1, as `Table::eval_from` computes them.
#[derive(Clone, Copy, Debug)]
struct NipSegment {
    x0: f64,
    x1: f64,
    dx: f64,
    y0: [f64; 2],
    dy: [f64; 2],
}

impl NipSegment {
    /// Holds no radius (NaN bounds): the next refresh searches.
    const NONE: NipSegment = NipSegment {
        x0: f64::NAN,
        x1: f64::NAN,
        dx: f64::NAN,
        y0: [f64::NAN; 2],
        dy: [f64::NAN; 2],
    };

    fn holds(&self, r: f64) -> bool {
        r > self.x0 && r < self.x1
    }
}

#[derive(Clone, Debug)]
pub struct Lumped {
    pub winding: Winding,
    pub t0: f64,
    pub radius0: f64,
    pub mill_roll_mass0: f64,
    pub m_cw: f64,
    pub m_s: f64,
    pub m_p: f64,
    pub c_w: f64,
    pub b_w: f64,
    pub c_s: f64,
    pub b_s: f64,
    pub c_p: f64,
    pub b_p: f64,
    pub nip_stiffness: Table,
    pub nip_damping: Table,
    pub excitations: Vec<Excitation>,
    pub drive_count: usize,
    /// The feeding drive: the linear motor, or a conventional drive with its own states.
    pub drive: Drive,
    // Parameters refreshed once per controller sample (the winding changes over hours).
    pub m_w: f64,
    /// 1/M of M_W (at this sample), M_CW, M_S, M_P: the right-hand side multiplies.
    pub inverse_mass: [f64; 4],
    /// Radius and its rate at the sample instant `t_sample`; within a sample the radius is
    /// advanced linearly (the neglected ½·R''·T² is below 1e-15 m).
    pub t_sample: f64,
    pub radius_sample: f64,
    pub radius_rate_sample: f64,
    pub k_cw: f64,
    pub b_cw: f64,
    table_hint: usize,
    /// The nip tables' segment holding the radius (both tables share the radius column),
    /// kept while the radius stays strictly inside it: a winding crosses a segment in
    /// minutes, so the per-sample refresh is one comparison and the interpolation.
    nip_segment: NipSegment,
    /// Force commands of the drives, held over the sample (zero-order hold).
    pub force_command: [f64; 2],
    /// The largest force set point per drive of the run (N): the pressures a cylinder
    /// reaches, for the stability bound.
    force_max_per_drive: f64,
}

impl Lumped {
    pub fn new(c: &Config) -> Self {
        let t0 = c.time.start;
        let winding = Winding::new(&c.winding, t0);
        let p = &c.plant;
        let mut plant = Lumped {
            radius0: winding.radius(t0),
            winding,
            t0,
            mill_roll_mass0: p.mill_roll_mass,
            m_cw: p.contact_roll_mass,
            m_s: p.slider_mass,
            m_p: p.frame_mass,
            c_w: p.mill_roll_stiffness,
            b_w: p.mill_roll_damping,
            c_s: p.slider_stiffness,
            b_s: p.slider_damping,
            c_p: p.frame_stiffness,
            b_p: p.frame_damping,
            nip_stiffness: Table::new(c.nip.radius.clone(), c.nip.stiffness.clone()),
            nip_damping: Table::new(c.nip.radius.clone(), c.nip.damping.clone()),
            excitations: c
                .excitation
                .iter()
                .map(|e| {
                    let h = c.time.sample_time / c.time.substeps as f64;
                    Excitation::new(e, c.time.sample_time, h)
                        .with_contact_roll_radius(p.contact_roll_radius)
                })
                .collect(),
            drive_count: c.drive.count,
            drive: Drive::new(&c.drive, t0),
            m_w: 0.0,
            inverse_mass: [
                0.0,
                1.0 / p.contact_roll_mass,
                1.0 / p.slider_mass,
                1.0 / p.frame_mass,
            ],
            t_sample: t0,
            radius_sample: 0.0,
            radius_rate_sample: 0.0,
            k_cw: 0.0,
            b_cw: 0.0,
            table_hint: 0,
            nip_segment: NipSegment::NONE,
            force_command: [0.0; 2],
            force_max_per_drive: c
                .schedule
                .iter()
                .filter_map(|e| e.force_set)
                .fold(c.drive.force_set, f64::max)
                .max(0.0)
                / c.drive.count as f64,
        };
        plant.on_sample(t0, 0);
        plant
    }

    /// Whether the per-sample refresh can change the excitation at the sample instant itself
    /// (then an input evaluated there before the refresh must not be reused).
    pub fn refresh_changes_input(&self) -> bool {
        self.excitations
            .iter()
            .any(Excitation::refresh_changes_input)
    }

    /// Whether every sine's `sine_at_sample` is Some at each sample instant in [from, to] the
    /// plant is refreshed at (`Excitation::sine_settled_over`): the exact step may skip its
    /// checks (`Excitation::settled_sine`).
    pub fn sines_settled_over(&self, from: f64, to: f64) -> bool {
        self.excitations
            .iter()
            .all(|e| !e.is_sine() || e.sine_settled_over(from, to))
    }

    /// Refresh the slowly varying parameters of the winding at sample `sample` (counted from
    /// `t0`), at its instant `t`.
    #[inline(always)]
    pub fn on_sample(&mut self, t: f64, sample: u64) {
        self.refresh_winding(t);
        self.refresh_excitations(t, sample);
    }

    /// `on_sample`'s winding parameters (radius, its rate, M_W, the nip's C_CW and b_CW) at
    /// instant t: functions of t alone (`on_block_end` refreshes them after a block's
    /// samples, which step with the first sample's).
    #[inline(always)]
    pub fn refresh_winding(&mut self, t: f64) {
        let r = self.winding.radius(t);
        self.t_sample = t;
        self.radius_sample = r;
        self.radius_rate_sample = self.winding.radius_rate_at(r);
        self.m_w = self.mill_roll_mass_at(t);
        self.inverse_mass[0] = 1.0 / self.m_w;
        if self.nip_segment.holds(r) {
            self.interpolate_nip(r);
        } else {
            self.refresh_nip(r);
        }
    }

    /// `on_sample` at the sample after a block of samples (`exact::BLOCK`) whose samples
    /// inside were not refreshed: the winding from t, the excitations as
    /// `Excitation::on_block_end` (a linear motor: no conventional drive to refresh).
    #[inline(always)]
    pub fn on_block_end(&mut self, t: f64, sample: u64) {
        self.refresh_winding(t);
        match self.excitations.as_mut_slice() {
            [e] => e.on_block_end(t, sample, &self.winding),
            excitations => {
                for e in excitations {
                    e.on_block_end(t, sample, &self.winding);
                }
            }
        }
    }

    /// `on_sample`'s excitations at sample `sample` (instant t) and a conventional drive's
    /// sample: every sample, in turn (a sine's phase advances by one sample's rotation).
    #[inline(always)]
    pub fn refresh_excitations(&mut self, t: f64, sample: u64) {
        match self.excitations.as_mut_slice() {
            // One excitation (the paper's sine): straight code, no loop.
            [e] => e.on_sample(t, sample, &self.winding),
            excitations => {
                for e in excitations {
                    e.on_sample(t, sample, &self.winding);
                }
            }
        }
        if let Some(d) = &mut self.drive.conventional {
            d.on_sample(t);
        }
    }

    /// The commands held before the first sample of a run started in `state`: the linear
    /// motor's force states (its current loop settled), a conventional drive's share of the
    /// set force `force_share` (N).
    pub fn hold_initial_commands(&mut self, state: &State, force_share: f64) {
        for i in 0..2 {
            let command = if self.drive.exact_steppable() {
                state[F1 + i]
            } else {
                force_share
            };
            self.hold_command(i, command);
        }
    }

    /// Hold drive `i`'s command (N) over the sample; a spindle's extension target follows
    /// (the extension that presses with it in static equilibrium, retreating with the roll).
    #[inline]
    pub fn hold_command(&mut self, i: usize, command: f64) {
        self.force_command[i] = command;
        self.follow_command(i, command);
    }

    /// `hold_command` for both drives at once, the commands stored as one pair: the exact
    /// step reads them as one (a pair load straddling two separate stores would wait for
    /// them to reach the cache).
    #[inline]
    pub fn hold_commands(&mut self, commands: [f64; 2]) {
        self.hold_motor_commands(commands);
        for (i, command) in commands.into_iter().enumerate() {
            self.follow_command(i, command);
        }
    }

    /// `hold_commands` for the linear motor (nothing follows: no test per sample).
    #[inline(always)]
    pub fn hold_motor_commands(&mut self, commands: [f64; 2]) {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::*;
            // One 16-byte store (SSE2, every x86-64): the compiler splits an array copy.
            // SAFETY: an unaligned store of the two elements of `force_command`.
            unsafe {
                let pair = _mm_set_pd(commands[1], commands[0]);
                _mm_storeu_pd(self.force_command.as_mut_ptr(), pair);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.force_command = commands;
        }
    }

    /// What follows drive `i`'s new command (a conventional drive's source or target).
    #[inline]
    fn follow_command(&mut self, i: usize, command: f64) {
        if self.drive.conventional.is_none() {
            // The linear motor: nothing follows (one test per sample).
            return;
        }
        if let Some(d) = &mut self.drive.conventional {
            if let crate::drive::Actuator::Pneumatic(c) | crate::drive::Actuator::Hydraulic(c) =
                &d.actuator
            {
                d.source_command = c.pressure_for(command);
            }
        }
        if let Some(d) = &self.drive.conventional {
            if i == 0 && matches!(d.actuator, crate::drive::Actuator::SpindleSpring(_)) {
                let total = command * self.drive_count as f64;
                let y = self.static_positions(total);
                let growth = self.radius_sample - self.radius0;
                let target = d.spindle_extension(command, y[XS], y[XP]) - growth;
                let rate = -self.radius_rate_sample;
                if let Some(d) = &mut self.drive.conventional {
                    d.spindle_target = target;
                    d.spindle_target_rate = rate;
                }
            }
        }
    }

    /// Whether the play of a conventional drive is open at state y.
    #[inline]
    pub fn play_open(&self, y: &State) -> bool {
        self.drive
            .conventional
            .as_ref()
            .is_some_and(|d| d.play > 0.0 && d.play_open(y))
    }

    /// The state at rest without force: the rolls just touching (the unloaded
    /// configuration), a conventional drive's play in the middle of its dead zone.
    pub fn at_rest(&self) -> State {
        let mut y = [0.0; N_STATE];
        if let Some(d) = &self.drive.conventional {
            y[XS] = 0.5 * d.play_at(Place::RollBearing);
            d.at_rest(y[XS], &mut y);
        }
        y
    }

    /// The first instant in (t, t_end] at which an excitation's value may jump
    /// (`Excitation::jump_within`): RK4 splits its step there.
    #[inline]
    pub fn jump_within(&self, t: f64, t_end: f64) -> Option<f64> {
        crate::excitation::first_jump_within(&self.excitations, t, t_end)
    }

    /// The nip stiffness and damping at radius `r` inside the cached segment:
    /// Table::eval_from's expression on its operands, the same bits.
    #[inline(always)]
    fn interpolate_nip(&mut self, r: f64) {
        (self.k_cw, self.b_cw) = self.nip_in_segment(r);
    }

    /// C_CW and b_CW at radius `r` by the cached segment's line (`interpolate_nip`).
    #[inline(always)]
    fn nip_in_segment(&self, r: f64) -> (f64, f64) {
        let s = &self.nip_segment;
        let dr = r - s.x0;
        (s.y0[0] + s.dy[0] * dr / s.dx, s.y0[1] + s.dy[1] * dr / s.dx)
    }

    /// C_CW (N/m), b_CW (N·s/m) and 1/M_W (1/kg) at instant t as `refresh_winding` sets
    /// them, the plant left as it is: the nip's cached table segment, or the last refresh's
    /// values where t's radius lies outside it (a block of samples at a segment's end).
    #[inline(always)]
    pub fn nip_parameters_at(&self, t: f64) -> [f64; 3] {
        let r = self.winding.radius(t);
        let (k, b) = if self.nip_segment.holds(r) {
            self.nip_in_segment(r)
        } else {
            (self.k_cw, self.b_cw)
        };
        [k, b, 1.0 / self.mill_roll_mass_at(t)]
    }

    /// M_W (kg) at instant t: the empty core's mass and the film wound on it.
    #[inline(always)]
    fn mill_roll_mass_at(&self, t: f64) -> f64 {
        self.mill_roll_mass0 + self.winding.film_mass(t)
    }

    /// The radius left the cached segment: the segment holding `r` (`NipSegment::NONE` at or
    /// beyond the tables' ends, clamped there), then the values (every few minutes).
    #[inline(never)]
    fn refresh_nip(&mut self, r: f64) {
        let k = self.nip_stiffness.segment(r, &mut self.table_hint);
        let b = self.nip_damping.segment(r, &mut self.table_hint);
        self.nip_segment = match (k, b) {
            (Some([x0, x1, k0, k1]), Some([_, _, b0, b1])) => NipSegment {
                x0,
                x1,
                dx: x1 - x0,
                y0: [k0, b0],
                dy: [k1 - k0, b1 - b0],
            },
            _ => NipSegment::NONE,
        };
        if self.nip_segment.holds(r) {
            self.interpolate_nip(r);
        } else {
            self.k_cw = self.nip_stiffness.eval_from(r, &mut self.table_hint);
            self.b_cw = self.nip_damping.eval_from(r, &mut self.table_hint);
        }
    }

    pub fn ideal_current_loop(&self) -> bool {
        self.drive.conventional.is_none() && self.drive.motor.ideal_current_loop()
    }

    #[inline]
    pub fn excitation(&self, t: f64) -> ExcitationValues {
        let mut v = ExcitationValues::default();
        for e in &self.excitations {
            let (value, rate) = e.eval(t, &self.winding);
            match e.target {
                Target::MillRoll => v.force[0] += value,
                Target::ContactRoll => v.force[1] += value,
                Target::Slider => v.force[2] += value,
                Target::Frame => v.force[3] += value,
                Target::Surface => {
                    v.surface += value;
                    v.surface_rate += rate;
                }
            }
        }
        v
    }

    /// Penetration delta (m) and its rate (m/s).
    #[inline]
    pub fn penetration(&self, t: f64, y: &[f64], e: &ExcitationValues) -> (f64, f64) {
        let rate_r = self.radius_rate_sample;
        let growth = self.radius_sample - self.radius0 + rate_r * (t - self.t_sample);
        let delta = growth + e.surface + y[XW] - y[XCW];
        let rate = rate_r + e.surface_rate + y[VW] - y[VCW];
        (delta, rate)
    }

    /// The change of the penetration over a step of `theta` (s) with state increment `dy`
    /// and the excitation `e0` before and `e` after it: `penetration`'s terms' changes, the
    /// radius's linear advance exactly rate·θ (no round-off of t + θ or of the positions).
    #[inline]
    pub fn penetration_change(
        &self,
        e0: &ExcitationValues,
        theta: f64,
        dy: &[f64],
        e: &ExcitationValues,
    ) -> f64 {
        self.radius_rate_sample * theta + (e.surface - e0.surface) + dy[XW] - dy[XCW]
    }

    /// Total actuator force (N) of the drives toward the mill roll: the linear motors' force
    /// (ripple included), a cylinder's piston force or a spindle's thread force.
    #[inline]
    pub fn motor_force(&self, y: &State) -> f64 {
        match &self.drive.conventional {
            None => self.drive.motor.force(y),
            Some(d) => d.count * d.forces(y, 0.0).push,
        }
    }

    /// Total force (N) with which the drives push the slider toward the mill roll: the
    /// motor force of the linear motor, the link force of a conventional drive.
    pub fn link_force(&self, t: f64, y: &State) -> f64 {
        match &self.drive.conventional {
            None => self.drive.motor.force(y),
            Some(d) => d.count * d.forces(y, t - self.t_sample).link,
        }
    }

    /// Nip force (N) at time t.
    pub fn nip(&self, t: f64, y: &State) -> f64 {
        let e = self.excitation(t);
        let (d, r) = self.penetration(t, y, &e);
        nip_force(d, r, self.k_cw, self.b_cw)
    }

    /// Static equilibrium under a total pressing force `force` (N) at t0, the contact-roll
    /// side retreating with the growing roll.
    pub fn equilibrium(&self, force: f64) -> State {
        let mut y = self.static_positions(force);
        let retreat = self.winding.radius_rate(self.t0);
        y[VCW] = retreat;
        y[VS] = retreat;
        let per_drive = force / self.drive_count as f64;
        if let Some(d) = &self.drive.conventional {
            d.equilibrium(per_drive, y[XS], y[XP], retreat, &mut y);
            return y;
        }
        y[F1] = per_drive;
        if self.drive_count > 1 {
            y[F1 + 1] = per_drive;
        }
        y
    }

    /// Positions of the four masses in static equilibrium under a total pressing force
    /// `force` (N) at t0 (the other states 0).
    fn static_positions(&self, force: f64) -> State {
        let mut y = [0.0; N_STATE];
        y[XP] = force / self.c_p;
        y[XW] = -force / self.c_w;
        let delta = force.max(0.0) / self.k_cw;
        y[XCW] = y[XW] - delta;
        // The slider pushes the contact roll toward the mill roll through C_S:
        // C_S·(x_cw − x_s) = F, the slider sits F/C_S further toward the mill roll.
        y[XS] = y[XCW] - force / self.c_s;
        y
    }

    /// A bound on the magnitude of the plant's eigenvalues (rad/s), from Gershgorin discs of
    /// M⁻¹K and M⁻¹C with the stiffest nip of the table and the lightest wound roll. Closing
    /// fast, the ElastoGap clamp makes the nip force 2·C·delta (contact.rs): the effective
    /// nip stiffness is up to twice the table's, so the bound takes 2·C.
    pub fn max_eigenvalue_bound(&self, k_nip_max: f64, b_nip_max: f64) -> f64 {
        let k_nip_max = 2.0 * k_nip_max;
        let m_w = self.mill_roll_mass0.min(self.m_w);
        let k = [
            (2.0 * k_nip_max + self.c_w) / m_w,
            2.0 * (k_nip_max + self.c_s) / self.m_cw,
            2.0 * self.c_s / self.m_s,
            self.c_p / self.m_p,
        ];
        let c = [
            (2.0 * b_nip_max + self.b_w) / m_w,
            2.0 * (b_nip_max + self.b_s) / self.m_cw,
            2.0 * self.b_s / self.m_s,
            self.b_p / self.m_p,
        ];
        let w = k.iter().cloned().fold(0.0, f64::max).sqrt();
        let d = c.iter().cloned().fold(0.0, f64::max);
        let plant = (w + d).max(self.drive.motor.current_loop_rate);
        match &self.drive.conventional {
            None => plant,
            Some(drive) => plant.max(drive.eigenvalue_bound(self.m_s, self.force_max_per_drive)),
        }
    }

    /// Continuous state matrix (8×8, states [x_w, x_cw, x_s, x_p, v_w, v_cw, v_s, v_p]) at
    /// time t with the contact closed and the electronic damping as an ideal continuous
    /// velocity feedback `F_d = B_L·(v_s − v_p)`.
    pub fn state_matrix(&self, t: f64, damping_constant: f64) -> [[f64; 8]; 8] {
        let r = self.winding.radius(t);
        let m = [self.mill_roll_mass_at(t), self.m_cw, self.m_s, self.m_p];
        let (kn, bn) = (self.nip_stiffness.eval(r), self.nip_damping.eval(r));
        let mut k = [[0.0; 4]; 4];
        let mut c = [[0.0; 4]; 4];
        let couple = |mat: &mut [[f64; 4]; 4], i: usize, j: Option<usize>, v: f64| {
            mat[i][i] += v;
            if let Some(j) = j {
                mat[j][j] += v;
                mat[i][j] -= v;
                mat[j][i] -= v;
            }
        };
        couple(&mut k, 0, None, self.c_w);
        couple(&mut k, 0, Some(1), kn);
        couple(&mut k, 1, Some(2), self.c_s);
        couple(&mut k, 3, None, self.c_p);
        couple(&mut c, 0, None, self.b_w);
        couple(&mut c, 0, Some(1), bn);
        couple(&mut c, 1, Some(2), self.b_s);
        couple(&mut c, 3, None, self.b_p);
        // Electronic damper between slider (2) and frame (3).
        couple(&mut c, 2, Some(3), damping_constant);
        let mut a = [[0.0; 8]; 8];
        for i in 0..4 {
            a[i][i + 4] = 1.0;
            for j in 0..4 {
                a[i + 4][j] = -k[i][j] / m[i];
                a[i + 4][j + 4] = -c[i][j] / m[i];
            }
        }
        a
    }
}

impl System<N_STATE> for Lumped {
    type Input = ExcitationValues;

    #[inline]
    fn input(&self, t: f64) -> ExcitationValues {
        self.excitation(t)
    }

    #[inline]
    fn rhs(&self, t: f64, y: &State, e: &ExcitationValues) -> State {
        match &self.drive.conventional {
            None => self.rhs_linear_motor(t, y, e),
            Some(d) => self.rhs_conventional(d, t, y, e),
        }
    }

    #[inline]
    fn event(&self, t: f64, y: &State, e: &ExcitationValues) -> f64 {
        self.penetration(t, y, e).0
    }

    #[inline]
    fn event_rate(&self, t: f64, y: &State, e: &ExcitationValues) -> f64 {
        self.penetration(t, y, e).1
    }

    #[inline]
    fn event_change(
        &self,
        from: (f64, &State, &ExcitationValues),
        to: (f64, &State, &State, &ExcitationValues),
    ) -> f64 {
        self.penetration_change(from.2, to.0, to.1, to.3)
    }

    /// A conventional drive's play closing or opening splits the RK4 step there.
    #[inline]
    fn switch(&self, _t: f64, y: &State, _e: &ExcitationValues) -> f64 {
        match &self.drive.conventional {
            Some(d) => d.switch(y),
            None => 1.0,
        }
    }
}

impl Lumped {
    /// The right-hand side with the linear motor (the paper's plant).
    #[inline]
    fn rhs_linear_motor<const N: usize>(
        &self,
        t: f64,
        y: &[f64; N],
        e: &ExcitationValues,
    ) -> [f64; N] {
        let (delta, delta_rate) = self.penetration(t, y, e);
        let f_nip = nip_force(delta, delta_rate, self.k_cw, self.b_cw);
        let f_s = self.c_s * (y[XCW] - y[XS]) + self.b_s * (y[VCW] - y[VS]);
        let f_mot = self.drive.motor.force(y);
        let mut dy = [0.0; N];
        dy[XW] = y[VW];
        dy[XCW] = y[VCW];
        dy[XS] = y[VS];
        dy[XP] = y[VP];
        let inv = &self.inverse_mass;
        dy[VW] = (-self.c_w * y[XW] - self.b_w * y[VW] - f_nip + e.force[0]) * inv[0];
        dy[VCW] = (f_nip - f_s + e.force[1]) * inv[1];
        dy[VS] = (f_s - f_mot + e.force[2]) * inv[2];
        dy[VP] = (-self.c_p * y[XP] - self.b_p * y[VP] + f_mot + e.force[3]) * inv[3];
        // First-order current loop; rate 0 when ideal (the state is the command).
        let [r1, r2] = self.drive.motor.force_rates(&self.force_command, y);
        dy[F1] = r1;
        dy[F1 + 1] = r2;
        dy
    }

    /// The right-hand side with a conventional drive: its moving mass between frame and
    /// slider (`count` in parallel), friction against the frame, the play at its place.
    #[inline]
    fn rhs_conventional(
        &self,
        d: &crate::drive::Conventional,
        t: f64,
        y: &State,
        e: &ExcitationValues,
    ) -> State {
        let (delta, delta_rate) = self.penetration(t, y, e);
        let f_nip = nip_force(delta, delta_rate, self.k_cw, self.b_cw);
        let play_bearing = d.play_at(Place::RollBearing);
        let f_s = backlash::force(
            y[XCW] - y[XS],
            y[VCW] - y[VS],
            play_bearing,
            self.c_s,
            self.b_s,
        );
        let drive = d.forces(y, t - self.t_sample);
        let n = d.count;
        let inv = &self.inverse_mass;
        let mut dy = [0.0; N_STATE];
        dy[XW] = y[VW];
        dy[XCW] = y[VCW];
        dy[XS] = y[VS];
        dy[XP] = y[VP];
        dy[XD] = y[VD];
        dy[VW] = (-self.c_w * y[XW] - self.b_w * y[VW] - f_nip + e.force[0]) * inv[0];
        dy[VCW] = (f_nip - f_s + e.force[1]) * inv[1];
        dy[VS] = (f_s - n * drive.link + e.force[2]) * inv[2];
        // On the moving mass along +z: the link's reaction, the actuator's push toward the
        // mill roll, the hardware damper; friction against the frame (Karnopp: what sticking
        // takes is the force beyond following the frame's acceleration).
        let f_other = drive.link - drive.push + drive.damper;
        let frame =
            -self.c_p * y[XP] - self.b_p * y[VP] + n * (drive.push - drive.damper) + e.force[3];
        let a_frame = frame * inv[3];
        let f_friction = d
            .friction
            .force(y[VD] - y[VP], f_other - d.mass * a_frame, d.mass);
        dy[VD] = (f_other + f_friction) * d.inverse_mass;
        dy[VP] = (frame - n * f_friction) * inv[3];
        dy[DA..=DS].copy_from_slice(&drive.rates);
        dy
    }
}

/// States of the plant with the linear motor (0–9: no drive states).
pub const N_LINEAR: usize = 10;

/// The plant with the linear motor on its own ten states: RK4 on it does the work it did
/// before the conventional drives' states were appended (the same arithmetic, so the same
/// bits as stepping the full state, whose drive states stay 0).
pub struct LinearMotorPlant<'a>(pub &'a Lumped);

impl System<N_LINEAR> for LinearMotorPlant<'_> {
    type Input = ExcitationValues;

    #[inline]
    fn input(&self, t: f64) -> ExcitationValues {
        self.0.excitation(t)
    }

    #[inline]
    fn rhs(&self, t: f64, y: &[f64; N_LINEAR], e: &ExcitationValues) -> [f64; N_LINEAR] {
        self.0.rhs_linear_motor(t, y, e)
    }

    #[inline]
    fn event(&self, t: f64, y: &[f64; N_LINEAR], e: &ExcitationValues) -> f64 {
        self.0.penetration(t, y, e).0
    }

    #[inline]
    fn event_rate(&self, t: f64, y: &[f64; N_LINEAR], e: &ExcitationValues) -> f64 {
        self.0.penetration(t, y, e).1
    }

    #[inline]
    fn event_change(
        &self,
        from: (f64, &[f64; N_LINEAR], &ExcitationValues),
        to: (f64, &[f64; N_LINEAR], &[f64; N_LINEAR], &ExcitationValues),
    ) -> f64 {
        self.0.penetration_change(from.2, to.0, to.1, to.3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn config(force: f64) -> Config {
        let json = format!(
            r#"{{
            "time": {{"start": 3500.0, "end": 3501.0}},
            "winding": {{"core_radius": 0.15, "film_thickness": 14.8e-6, "speed": 8.33,
                         "width": 10.0, "film_density": 1390.0}},
            "nip": {{"radius": [0.15, 0.8], "stiffness": [8e6, 9e6], "damping": [5e3, 5e3]}},
            "plant": {{"mill_roll_mass": 2500.0, "contact_roll_mass": 1200.0,
                       "slider_mass": 600.0, "frame_mass": 4000.0,
                       "mill_roll_stiffness": 3.7e7, "mill_roll_damping": 2e4,
                       "slider_stiffness": 5e8, "slider_damping": 4e4,
                       "frame_stiffness": 1.4e8, "frame_damping": 3e4,
                       "contact_roll_radius": 0.15}},
            "drive": {{"force_set": {force}}}
        }}"#
        );
        Config::from_json(&json).unwrap()
    }

    #[test]
    fn equilibrium_has_no_acceleration_and_presses_with_the_set_force() {
        for force in [0.0, 3000.0] {
            let c = config(force);
            let mut plant = Lumped::new(&c);
            let y = plant.equilibrium(force);
            plant.force_command = [y[F1], y[F1 + 1]];
            let t = c.time.start;
            let u = plant.input(t);
            let dy = plant.rhs(t, &y, &u);
            for (i, a) in dy[VW..=VP].iter().enumerate() {
                // Accelerations vanish up to round-off of forces of order `force`.
                assert!(a.abs() < 1e-9, "force {force}: acceleration {i} = {a}");
            }
            assert!((plant.nip(t, &y) - force).abs() < 1e-6 * force.max(1.0));
            // The contact-roll side retreats with the growing roll, the rest stands.
            assert_eq!(dy[XCW], plant.winding.radius_rate(t));
            assert_eq!(dy[XW], 0.0);
        }
    }

    #[test]
    fn the_per_sample_nip_refresh_equals_the_table_lookup_bit_for_bit() {
        // From the empty core past the table's last radius: every segment, its ends and the
        // clamped range, growing sample by sample (and a jump back).
        let mut c = config(3000.0);
        c.time.start = 0.0;
        c.winding.film_thickness = 2e-3;
        c.nip.radius = vec![0.2, 0.3, 0.45, 0.6];
        c.nip.stiffness = vec![8e6, 8.3e6, 8.1e6, 9e6];
        c.nip.damping = vec![5e3, 5.2e3, 5.5e3, 5.1e3];
        let mut plant = Lumped::new(&c);
        let times = (0..20_000).map(|k| k as f64 * 0.01).chain([3.0, 150.0]);
        for (k, t) in times.enumerate() {
            plant.on_sample(t, k as u64);
            let r = plant.winding.radius(t);
            assert_eq!(plant.k_cw, plant.nip_stiffness.eval(r), "r = {r}");
            assert_eq!(plant.b_cw, plant.nip_damping.eval(r), "r = {r}");
        }
        assert!(plant.winding.radius(199.99) > 0.6);
    }

    #[test]
    fn the_linear_motor_on_its_ten_states_steps_like_the_full_state_bit_for_bit() {
        // A 2 kN pull at 10 Hz, the current loop at 1 kHz: RK4 over 0.1 s both ways.
        use crate::stepper::rk4;
        let mut c = config(3000.0);
        c.excitation = serde_json::from_str(
            r#"[{"kind": "sine", "target": "contact_roll", "amplitude": 2000.0,
                 "frequency": 10.0}]"#,
        )
        .unwrap();
        let mut plant = Lumped::new(&c);
        let mut full = plant.equilibrium(3000.0);
        plant.force_command = [1400.0, 1600.0];
        let mut ten = [0.0; N_LINEAR];
        ten.copy_from_slice(&full[..N_LINEAR]);
        let h = 31.25e-6;
        for k in 0..3200 {
            let t = c.time.start + k as f64 * h;
            full = rk4(&plant, t, &full, h);
            ten = rk4(&LinearMotorPlant(&plant), t, &ten, h);
        }
        assert_eq!(full[..N_LINEAR], ten);
        assert!(full[N_LINEAR..].iter().all(|&x| x == 0.0));
    }

    #[test]
    fn stability_bound_covers_the_nip_stiffened_by_the_clamp() {
        // Two equal masses on a dominant nip, the rest soft: while the clamp acts the nip is
        // a spring 2·C, so the pair vibrates at ω = sqrt(2·C·(1/m + 1/m)) = 2·sqrt(C/m).
        let mut c = config(3000.0);
        c.plant.mill_roll_mass = 1000.0;
        c.plant.contact_roll_mass = 1000.0;
        c.winding.frozen = true;
        c.time.start = 0.0;
        c.plant.mill_roll_stiffness = 1.0;
        c.plant.slider_stiffness = 1.0;
        c.plant.frame_stiffness = 1.0;
        let plant = Lumped::new(&c);
        let k_nip: f64 = 1e10;
        let clamped = (2.0 * k_nip * (2.0 / 1000.0)).sqrt();
        let bound = plant.max_eigenvalue_bound(k_nip, 0.0);
        assert!(
            bound >= clamped,
            "bound {bound} below the clamped nip's {clamped} rad/s"
        );
    }
}
