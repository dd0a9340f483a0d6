//! The rigid-body X8 in a loop with latency: a measurement delay of whole ticks and an actuator delay resolved to
//! a tenth of a tick, for the latency-compensation test (`tests/latency_closed_loop.rs`) and its figures
//! (`examples/latency_figures.rs`).
//!
//! Unlike the recordings, the X8 here reports its tracking marker at the airframe's `marker_offset` (10.7 cm
//! above the COM), as the exudyn plant does: the marker's velocity carries ω × r, and with it the rigid body
//! reproduces the exudyn loop's delay intolerance (issue 22: its nominal funnel RMS ‖e‖ 0.0251 against exudyn's
//! 0.0253, and the same rate-loop limit cycle from one tick of delay), which the COM-tracking body does not.
use std::collections::VecDeque;

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::{Airframe, Controller, Measurement, MotorValues};
use nalgebra::Vector3;

use crate::RigidBody;

/// Controller tick, s.
pub const STEP: f64 = 0.005;
/// Plant substeps per tick: an actuator delay switches the thrusts on this grid (0.5 ms).
pub const SUBSTEPS: usize = 10;

/// Where the loop's latency sits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delay {
    /// The controller sees the marker state of this many ticks ago (the start state before that).
    pub measurement_ticks: usize,
    /// A tick's thrusts reach the plant this long after the tick, s (rounded to STEP / SUBSTEPS); before the first
    /// ones arrive the plant flies them already.
    pub actuator: f64,
}

impl Delay {
    pub const NONE: Delay = Delay {
        measurement_ticks: 0,
        actuator: 0.0,
    };

    /// The whole loop latency, s.
    pub fn total(&self) -> f64 {
        self.measurement_ticks as f64 * STEP + self.actuator
    }
}

/// How a delayed flight went.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayedFlight {
    /// Time flown before ‖e‖ reached 1 m or a thrust was not finite (the whole duration if neither), s.
    pub flown: f64,
    /// RMS and largest ‖e‖ of the controller (its `error.norm`), m.
    pub rms_error: f64,
    pub max_error: f64,
    /// Smallest funnel constraint H (1 without funnel).
    pub min_h: f64,
    /// RMS of ‖p − p_mission(t)‖: the marker against the mission at the plant's own time, m.
    pub rms_mission_error: f64,
    /// RMS of the tick-to-tick change of the body moment from t = 1 s on, N·m: a smooth flight changes it by
    /// ≈ 0.001 N·m a tick, the rate loop's limit cycle by 0.1 N·m and more.
    pub moment_chatter: f64,
}

impl DelayedFlight {
    pub fn completed(&self, seconds: f64) -> bool {
        self.flown >= seconds
    }
}

/// Flies `controller` (built with the shipped mission, which also gives the mission error) for `seconds` on the
/// rigid-body X8 with its tracking marker, through `delay`.
pub fn fly(controller: &mut Controller, delay: Delay, seconds: f64) -> DelayedFlight {
    let offset = Vector3::from(Airframe::x8().marker_offset);
    let mut plant = RigidBody::x8(2.025);
    plant.position -= offset;
    let lag = (delay.actuator / STEP * SUBSTEPS as f64).round() as usize;
    let mut measurements: VecDeque<Measurement> = VecDeque::new();
    // The thrusts of each coming substep.
    let mut thrusts: VecDeque<MotorValues> = VecDeque::new();
    let ticks = (seconds / STEP).round() as usize;
    let mut flight = DelayedFlight {
        flown: seconds,
        rms_error: 0.0,
        max_error: 0.0,
        min_h: f64::INFINITY,
        rms_mission_error: 0.0,
        moment_chatter: 0.0,
    };
    let (mut error_sq, mut mission_sq, mut chatter_sq, mut chatter_ticks) = (0.0, 0.0, 0.0, 0usize);
    let mut last_moment: Option<Vector3<f64>> = None;
    let mut flown_ticks = ticks;
    for k in 0..ticks {
        let t = k as f64 * STEP;
        let marker = plant.measurement_at(&offset);
        measurements.push_back(marker);
        if measurements.len() > delay.measurement_ticks + 1 {
            measurements.pop_front();
        }
        let out = controller
            .step(&measurements[0], &ReferenceInput::Mission, STEP)
            .unwrap_or_else(|e| panic!("tick {k} refused: {e}"));
        let d = &out.diagnostics;
        if !(d.error_norm < 1.0 && out.motor_thrust.iter().all(|t| t.is_finite())) {
            flown_ticks = k;
            flight.flown = t;
            break;
        }
        error_sq += d.error_norm * d.error_norm;
        flight.max_error = flight.max_error.max(d.error_norm);
        flight.min_h = flight.min_h.min(d.constraint);
        let trajectory = controller.trajectory().expect("flown with the mission");
        mission_sq += (marker.position - trajectory.sample_translation(t)[0]).norm_squared();
        if t >= 1.0 {
            if let Some(m) = last_moment {
                chatter_sq += (out.moment - m).norm_squared();
                chatter_ticks += 1;
            }
        }
        last_moment = Some(out.moment);
        if thrusts.is_empty() {
            thrusts.extend(std::iter::repeat_n(out.motor_thrust, lag));
        }
        thrusts.extend(std::iter::repeat_n(out.motor_thrust, SUBSTEPS));
        for _ in 0..SUBSTEPS {
            let now = thrusts.pop_front().expect("queued above");
            plant.advance(&now, STEP / SUBSTEPS as f64, 1);
        }
    }
    let n = flown_ticks.max(1) as f64;
    flight.rms_error = (error_sq / n).sqrt();
    flight.rms_mission_error = (mission_sq / n).sqrt();
    flight.moment_chatter = (chatter_sq / chatter_ticks.max(1) as f64).sqrt();
    flight
}
