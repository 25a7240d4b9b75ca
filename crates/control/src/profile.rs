//! Set-point shaping of the state machine: the rate limit of a set point (separate rise and
//! fall rates, OPC 40083 ControlledParameterType SetRampUp / SetRampDown) and the
//! jerk-limited position profile of the position modes (approach, retract, roll change).

/// `current` moved toward `target` by at most `rise` (if the target is above) or `fall` (if
/// below), both per sample and > 0 (infinite: a step). The arithmetic of the controller's
/// symmetric force ramp (`DriveController::step`), so with `rise = fall` it gives the same bits.
#[inline]
pub fn rate_limited(current: f64, target: f64, rise: f64, fall: f64) -> f64 {
    let change = target - current;
    let max_change = if change > 0.0 { rise } else { fall };
    if libm::fabs(change) <= max_change {
        target
    } else {
        current + libm::copysign(max_change, change)
    }
}

/// Limits of a position profile: speed (m/s), acceleration (m/s²), jerk (m/s³), all finite
/// and > 0 (validated with the state machine's parameters).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileLimits {
    pub speed: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

/// Within this distance (m) and speed (m/s) of the target, and the acceleration within one
/// sample's change, the profile stops on it (so the jerk limit holds there too).
const ARRIVAL_DISTANCE: f64 = 1e-9;
const ARRIVAL_SPEED: f64 = 1e-6;
/// Margin on the jerk term of the stop distance (see `Profile`).
const BRAKE_MARGIN: f64 = 1.2;

/// The speed (m/s) from which a jerk-limited stop (acceleration `a`, jerk `j`, starting at
/// zero acceleration) covers `distance` (m): the inverse of the stop distance
/// `v²/(2a) + v·a/(2j)` when the stop reaches `a` (v ≥ a²/j, distance ≥ a³/j²), else of
/// the triangular stop's `v·√(v/j)`, `v = (j·d²)^(1/3)` (which ends in finite time).
fn stop_speed(distance: f64, a: f64, j: f64) -> f64 {
    if distance >= a * a * a / (j * j) {
        let c = a / (2.0 * j);
        a * (libm::sqrt(c * c + 2.0 * distance / a) - c)
    } else {
        libm::cbrt(j * distance * distance)
    }
}

/// Reference of the position loop: position (m), speed (m/s), acceleration (m/s²), moved
/// toward a target one sample at a time (online, so the target may change at any sample).
///
/// Per sample, from the state predicted once the acceleration is brought back to 0 at the
/// jerk limit (speed `v + a·|a|/(2J)`, the remaining distance less what that covers): the
/// speed from which a jerk-limited stop covers the remaining distance (`stop_speed`, with
/// the jerk taken 1.2 times lower: a margin for the one-sample lag of the discrete law,
/// found to leave no overshoot over moves of 1 µm to 0.3 m and limits over two decades),
/// limited to the speed limit, is the wanted speed; the acceleration that reaches it with
/// the acceleration back at 0 is `√(2J|Δv|)`, limited to A; the acceleration moves toward
/// it by at most J·T. So |jerk| ≤ J and |a| ≤ A by construction, and the move ends in
/// finite time.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Profile {
    pub position: f64,
    pub speed: f64,
    pub acceleration: f64,
}

impl Profile {
    /// At rest at `position`.
    pub const fn at(position: f64) -> Self {
        Profile {
            position,
            speed: 0.0,
            acceleration: 0.0,
        }
    }

    /// At rest on `target`.
    pub fn arrived(&self, target: f64) -> bool {
        self.position == target && self.speed == 0.0 && self.acceleration == 0.0
    }

    /// One sample of `sample_time` (s) toward `target` (m).
    pub fn step(&mut self, target: f64, limits: &ProfileLimits, sample_time: f64) {
        let (v_max, a_max, j_max) = (limits.speed, limits.acceleration, limits.jerk);
        let a = self.acceleration;
        let t_zero = libm::fabs(a) / j_max;
        let speed_ahead = self.speed + 0.5 * a * t_zero;
        let covered = self.speed * t_zero + 0.5 * a * t_zero * t_zero
            - libm::copysign(j_max, a) * t_zero * t_zero * t_zero / 6.0;
        let d = target - self.position - covered;
        let v_stop = stop_speed(libm::fabs(d), a_max, j_max / BRAKE_MARGIN);
        let v_wanted = libm::copysign(v_stop.min(v_max), d);
        let dv = v_wanted - speed_ahead;
        let a_wanted = libm::copysign(libm::sqrt(2.0 * j_max * libm::fabs(dv)).min(a_max), dv);
        let da_max = j_max * sample_time;
        let da = (a_wanted - self.acceleration).max(-da_max).min(da_max);
        self.acceleration += da;
        self.speed += self.acceleration * sample_time;
        self.position += self.speed * sample_time;
        if libm::fabs(target - self.position) <= ARRIVAL_DISTANCE
            && libm::fabs(self.speed) <= ARRIVAL_SPEED
            && libm::fabs(a) <= da_max
        {
            *self = Profile::at(target);
        }
    }
}
