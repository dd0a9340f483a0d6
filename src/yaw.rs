//! The yaw reference the controller tracks: the raw target (mission tangent heading or `cmd.yaw`),
//! either passed through as the reference simulator does (`tangent_step`) or made C² (`smooth`, default).
//!
//! Why: the tangent rule of reference §10.4 holds ψ = 0 until ‖v_xy‖ passes 1e-5 m/s and then steps to the
//! tangent heading (−0.1106 rad at t = 0.015 s on the lemniscate); a step in ψ_ref drives every motor
//! request out of its band for several ticks (issue 12). An external `cmd.yaw` can step the same way.
//!
//! How (`smooth`): the reference is `target + ε`, where the offset ε = (ε, ε̇, ε̈) obeys the critically damped
//! 3rd-order law ε⃛ = −ω³ε − 3ω²ε̇ − 3ωε̈ (a triple pole at −ω, [`YAW_TRANSITION_BANDWIDTH`]), solved in closed
//! form per tick, so it decays without oscillation or discretization error. Wherever the target is continuous
//! the reference follows it exactly up to the decaying ε; wherever it is not, ε absorbs the jump in value,
//! rate and acceleration, so the reference stays continuous in all three. The jumps are:
//! * the first tick: the reference starts at rest at the vehicle's measured yaw;
//! * a mission's switch between the held heading (‖v_xy‖ below [`YAW_HOLD_SPEED`](crate::trajectory::YAW_HOLD_SPEED),
//!   before the start, after the end, or a hover mid-mission) and the tangent heading, either way;
//! * every tick of `reference = external`, whose `cmd.yaw` carries no rate: a changed value is a step;
//! * a target that lands more than [`YAW_JUMP_TOLERANCE`] from its own prediction (the tangent flipping by π
//!   where the path reverses between two ticks).
//!
//! Heading wrap-around: jumps are taken the short way round (wrapped to [−π, π)); the reference's value is
//! wrapped to [−π, π) like the atan2 target, so it steps by 2π where the heading crosses ±π. The controller
//! wraps its yaw error, and per-tick changes must be compared wrapped.
use serde::{Deserialize, Serialize};

use crate::attitude::wrap_angle;
use crate::trajectory::{Trajectory, TrajectorySample};

/// ω of the transition's triple pole, rad/s. A 0.11-rad step then peaks at 0.27·ω·0.11 ≈ 0.30 rad/s and
/// 0.23·ω²·0.11 ≈ 2.5 rad/s² (its rate far below the lemniscate's own 2.5 rad/s) and has decayed to
/// 3e-3 of itself after 1 s.
pub const YAW_TRANSITION_BANDWIDTH: f64 = 10.0;

/// A target that lands farther than this (rad) from where its own value, rate and acceleration predicted
/// is a jump even within one kind: the tangent heading flips by π where the path reverses through
/// ‖v_xy‖ = 0 between two ticks, and swings fast where it passes close to it. A smooth target misses its
/// prediction by ≈ ψ⃛h³/6: at most 6.8e-7 rad on the lemniscate at 200 Hz (t = 2.565 s).
pub const YAW_JUMP_TOLERANCE: f64 = 1e-3;

/// An offset below this (rad, with its rate and acceleration scaled by 1/ω and 1/ω²) is dropped, so that the
/// reference is then the target exactly rather than within rounding of it; a nanoradian step is nothing
/// to a vehicle.
pub const YAW_OFFSET_FLOOR: f64 = 1e-9;

/// Which yaw reference the controller tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YawReference {
    /// C² in value, rate and acceleration: the target plus a decaying offset that absorbs its jumps.
    #[default]
    Smooth,
    /// The reference simulator's behaviour (§10.4): the target as it is, steps included.
    TangentStep,
}

impl YawReference {
    pub fn name(self) -> &'static str {
        match self {
            Self::Smooth => "smooth",
            Self::TangentStep => "tangent_step",
        }
    }
}

impl YawReference {
    /// Replaces `sample`'s yaw, rate and acceleration (the raw target, of `kind`) by this reference's.
    pub fn apply(
        self,
        state: &mut YawShaperState,
        sample: &mut TrajectorySample,
        kind: YawTargetKind,
        initial_yaw: f64,
        h: f64,
    ) {
        if self == Self::Smooth {
            let target = YawTarget {
                kind,
                value: [sample.yaw, sample.yaw_rate, sample.yaw_acc],
            };
            [sample.yaw, sample.yaw_rate, sample.yaw_acc] = state.advance(target, initial_yaw, h);
        }
    }
}

/// The mission's sample at `t` with its raw yaw target (the tangent rule of §10.4, `held_yaw` as for
/// [`Trajectory::sample`]) and which kind that target is.
pub fn mission_sample(
    trajectory: &Trajectory,
    t: f64,
    held_yaw: &mut f64,
) -> (TrajectorySample, YawTargetKind) {
    let sample = trajectory.sample(t, held_yaw);
    let kind = if trajectory.holds_yaw(t, &sample.vel) {
        YawTargetKind::Held
    } else {
        YawTargetKind::Tangent
    };
    (sample, kind)
}

/// Where a tick's yaw target comes from; a change of kind, and every `Input`, is a discontinuity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum YawTargetKind {
    /// The mission's tangent heading atan2(v_y, v_x), with its rate and acceleration (C² while it lasts).
    Tangent,
    /// The mission's held heading, zero rate and acceleration.
    Held,
    /// An external `cmd.yaw`, zero rate and acceleration, free to step every tick.
    Input,
}

/// A tick's raw yaw target: (ψ, ψ̇, ψ̈) in rad, rad/s, rad/s².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct YawTarget {
    pub kind: YawTargetKind,
    pub value: [f64; 3],
}

/// The smooth reference's state (part of the controller state and of FMU snapshots).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct YawShaperState {
    /// ε = reference − target at the last tick.
    pub offset: [f64; 3],
    /// The last tick's target; `None` before the first tick.
    pub previous: Option<YawTarget>,
}

/// ε after `dt` s of ε⃛ = −ω³ε − 3ω²ε̇ − 3ωε̈: ε(t) = e^{−ωt}(a + bt + ct²) matched to (ε, ε̇, ε̈) at 0.
fn decay(e: [f64; 3], omega: f64, dt: f64) -> [f64; 3] {
    let a = e[0];
    let b = e[1] + omega * a;
    let c = 0.5 * (e[2] + 2.0 * omega * b - omega * omega * a);
    let q = a + (b + c * dt) * dt;
    let q1 = b + 2.0 * c * dt;
    let q2 = 2.0 * c;
    let k = (-omega * dt).exp();
    [
        k * q,
        k * (q1 - omega * q),
        k * (q2 - 2.0 * omega * q1 + omega * omega * q),
    ]
}

impl YawShaperState {
    /// The smooth reference (ψ, ψ̇, ψ̈) of this tick, `h` s after the previous one. `initial_yaw` (the
    /// measured yaw, rad) is used only on the first tick, where the reference starts at rest there.
    pub fn advance(&mut self, target: YawTarget, initial_yaw: f64, h: f64) -> [f64; 3] {
        let t = target.value;
        self.offset = match self.previous {
            None => [wrap_angle(initial_yaw - t[0]), -t[1], -t[2]],
            Some(prev) => {
                let mut e = decay(self.offset, YAW_TRANSITION_BANDWIDTH, h);
                // Where the previous target would have gone; the reference continues from there.
                let p = prev.value;
                let predicted = [p[0] + (p[1] + 0.5 * p[2] * h) * h, p[1] + p[2] * h, p[2]];
                let jump = wrap_angle(t[0] - predicted[0]);
                let continues = prev.kind == target.kind
                    && target.kind != YawTargetKind::Input
                    && jump.abs() <= YAW_JUMP_TOLERANCE;
                if !continues {
                    e[0] -= jump;
                    e[1] -= t[1] - predicted[1];
                    e[2] -= t[2] - predicted[2];
                }
                e
            }
        };
        let w = YAW_TRANSITION_BANDWIDTH;
        let e = self.offset;
        if e[0].abs() + e[1].abs() / w + e[2].abs() / (w * w) < YAW_OFFSET_FLOOR {
            // Decayed: from here on the reference is the target itself, bit for bit.
            self.offset = [0.0; 3];
        }
        self.previous = Some(target);
        let e = self.offset;
        if e == [0.0; 3] {
            return t;
        }
        [wrap_angle(t[0] + e[0]), t[1] + e[1], t[2] + e[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_decay_matches_the_ode() {
        // Fine Euler integration of the same ODE from an arbitrary state.
        let omega = YAW_TRANSITION_BANDWIDTH;
        let mut x = [0.3, -1.0, 4.0];
        let n = 200_000;
        let dt = 0.2 / n as f64;
        for _ in 0..n {
            let jerk = -omega.powi(3) * x[0] - 3.0 * omega * omega * x[1] - 3.0 * omega * x[2];
            x = [x[0] + x[1] * dt, x[1] + x[2] * dt, x[2] + jerk * dt];
        }
        let exact = decay([0.3, -1.0, 4.0], omega, 0.2);
        for i in 0..3 {
            assert!(
                (x[i] - exact[i]).abs() < 1e-4 * (1.0 + exact[i].abs()),
                "{i}: {x:?} vs {exact:?}"
            );
        }
        // Composition: two half steps equal one step.
        let half = decay(decay([0.3, -1.0, 4.0], omega, 0.1), omega, 0.1);
        for i in 0..3 {
            assert!((half[i] - exact[i]).abs() < 1e-12);
        }
    }
}
