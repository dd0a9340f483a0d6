//! Minimum-jerk piecewise 7th-order polynomial trajectory and yaw reference (reference §10).
//!
//! Each axis (NED x, y, z) is an independent equality-constrained QP: on every segment
//! `p_s(τ) = Σ_{i=0..7} c_{s,i} τ^i` in local time `τ = t − t_s ∈ [0, T_s]`, minimize
//! `Σ_s ∫ (d³p_s/dτ³)² dτ` subject to
//! * both ends of every segment on their waypoints,
//! * velocity, acceleration and jerk continuous at interior waypoints (C³; snap is free),
//! * velocity, acceleration and jerk zero at the first and the last waypoint.
//!
//! The KKT system `[[2H, Aᵀ], [A, 0]]·[c; λ] = [0; b]` is solved with one dense LU per axis.
//! After the last waypoint the reference hovers there (v = a = jerk = 0) until and beyond the
//! mission horizon; before the first waypoint time it holds the first waypoint.
use std::path::Path;

use nalgebra::{DMatrix, DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Below this horizontal reference speed (m/s) the yaw reference is held (§10.4).
pub const YAW_HOLD_SPEED: f64 = 1e-5;

/// Polynomial order of every segment (7th order, 8 coefficients).
pub const POLY_ORDER: usize = 7;
const NC: usize = POLY_ORDER + 1;

/// A mission as stored in `config/missions/*.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    pub name: String,
    /// Optional free-text description (not used by the controller). Always serialized (as `null` when
    /// absent): the FMU's non-self-describing state encoding cannot skip a field.
    #[serde(default)]
    pub description: Option<String>,
    /// Waypoints `[x, y, z]`, NED, metres, relative to the start position.
    pub waypoints: Vec<[f64; 3]>,
    /// Waypoint times (s), one per waypoint, strictly increasing.
    pub times: Vec<f64>,
    /// Mission horizon (s); the reference hovers at the last waypoint from the last time until here.
    pub horizon: f64,
}

impl Mission {
    /// Parse and validate a mission from JSON text.
    ///
    /// Syntax and schema errors (including unknown fields) are reported on field `mission`
    /// with the line and column of the problem; rule violations name their JSON path.
    pub fn from_json_str(text: &str) -> Result<Self, ConfigError> {
        let mission: Mission = serde_json::from_str(text).map_err(|e| {
            ConfigError::new(
                "mission",
                format!(
                    "invalid mission JSON at line {}, column {}: {}",
                    e.line(),
                    e.column(),
                    e
                ),
            )
        })?;
        mission.validate()?;
        Ok(mission)
    }

    /// Read, parse and validate a mission file. Every error's rule names the file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new(
                "mission",
                format!("cannot read mission file `{}`: {}", path.display(), e),
            )
        })?;
        Self::from_json_str(&text)
            .map_err(|e| ConfigError::new(e.field, format!("{} (in `{}`)", e.rule, path.display())))
    }

    /// Check the rules the trajectory generator needs.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = self.waypoints.len();
        if n < 2 {
            return Err(ConfigError::new(
                "waypoints",
                format!("expected at least 2 waypoints, found {n}"),
            ));
        }
        if self.times.len() != n {
            return Err(ConfigError::new(
                "times",
                format!("expected one time per waypoint ({n}), found {}", self.times.len()),
            ));
        }
        for (k, wp) in self.waypoints.iter().enumerate() {
            for (i, c) in wp.iter().enumerate() {
                if !c.is_finite() {
                    return Err(ConfigError::new(
                        format!("waypoints[{k}][{i}]"),
                        format!("expected a finite coordinate (m), found {c}"),
                    ));
                }
            }
        }
        for (k, t) in self.times.iter().enumerate() {
            if !t.is_finite() {
                return Err(ConfigError::new(
                    format!("times[{k}]"),
                    format!("expected a finite time (s), found {t}"),
                ));
            }
        }
        if self.times[0] < 0.0 {
            return Err(ConfigError::new(
                "times[0]",
                format!("expected a first time >= 0 s, found {}", self.times[0]),
            ));
        }
        for k in 1..n {
            if self.times[k] <= self.times[k - 1] {
                return Err(ConfigError::new(
                    format!("times[{k}]"),
                    format!(
                        "expected strictly increasing times: times[{k}] = {} is not > times[{}] = {}",
                        self.times[k],
                        k - 1,
                        self.times[k - 1]
                    ),
                ));
            }
        }
        let last = self.times[n - 1];
        if !self.horizon.is_finite() || self.horizon < last {
            return Err(ConfigError::new(
                "horizon",
                format!(
                    "expected a finite horizon >= last waypoint time {last} s, found {}",
                    self.horizon
                ),
            ));
        }
        Ok(())
    }
}

/// Reference at one instant: position, its derivatives (NED) and the yaw reference.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrajectorySample {
    pub pos: Vector3<f64>,
    pub vel: Vector3<f64>,
    pub acc: Vector3<f64>,
    pub jerk: Vector3<f64>,
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_acc: f64,
}

/// Piecewise 7th-order polynomial trajectory (one polynomial per segment and axis).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Waypoint times (s), `segments.len() + 1` entries.
    times: Vec<f64>,
    /// `coeffs[s][axis][i]` multiplies `τ^i` on segment `s` (lowest power first).
    coeffs: Vec<[[f64; NC]; 3]>,
    first: Vector3<f64>,
    last: Vector3<f64>,
    horizon: f64,
}

/// Falling factorial `i (i−1) … (i−k+1)`, i.e. the factor of `τ^{i−k}` in `d^k τ^i / dτ^k`.
fn falling(i: usize, k: usize) -> f64 {
    if k > i {
        return 0.0;
    }
    ((i - k + 1)..=i).fold(1.0, |acc, v| acc * v as f64)
}

/// Row of the `k`-th derivative of `Σ c_i τ^i` at `τ` (coefficient i → `falling(i,k) τ^{i−k}`).
fn derivative_row(tau: f64, k: usize) -> [f64; NC] {
    let mut row = [0.0; NC];
    for (i, r) in row.iter_mut().enumerate().skip(k) {
        *r = falling(i, k) * tau.powi((i - k) as i32);
    }
    row
}

/// `FALLING[k][i]` = [`falling`]`(i, k)`, tabulated because [`eval_poly`] runs every tick; the products are
/// small integers, so the table holds exactly the values `falling` computes (a test checks it).
const FALLING: [[f64; NC]; NC] = {
    let mut table = [[0.0; NC]; NC];
    let mut k = 0;
    while k < NC {
        let mut i = k;
        while i < NC {
            let mut product = 1u64;
            let mut v = i - k + 1;
            while v <= i {
                product *= v as u64;
                v += 1;
            }
            table[k][i] = product as f64;
            i += 1;
        }
        k += 1;
    }
    table
};

/// Evaluate the `k`-th derivative of a polynomial with coefficients `c` (lowest first) at `τ`.
fn eval_poly(c: &[f64; NC], tau: f64, k: usize) -> f64 {
    // Horner on the derivative's coefficients.
    let mut acc = 0.0;
    for i in (k..NC).rev() {
        acc = acc * tau + FALLING[k][i] * c[i];
    }
    acc
}

impl Trajectory {
    /// Generate the minimum-jerk trajectory of a (validated) mission.
    pub fn from_mission(mission: &Mission) -> Result<Self, ConfigError> {
        mission.validate()?;
        let times = mission.times.clone();
        let n_seg = times.len() - 1;
        let durations: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();

        let n_var = NC * n_seg;
        // 2 per segment (ends), 3 per interior waypoint (v, a, jerk), 6 boundary (v, a, jerk at both ends).
        let n_con = 2 * n_seg + 3 * (n_seg - 1) + 6;
        let n = n_var + n_con;

        // Constraint matrix A (axis independent) and KKT matrix.
        let mut kkt = DMatrix::<f64>::zeros(n, n);
        // 2H blocks.
        for (s, &ts) in durations.iter().enumerate() {
            for i in 3..NC {
                for j in 3..NC {
                    let p = (i + j - 5) as i32;
                    let h = falling(i, 3) * falling(j, 3) * ts.powi(p) / p as f64;
                    kkt[(s * NC + i, s * NC + j)] = 2.0 * h;
                }
            }
        }
        // Constraint rows; `targets[r] = Some(k)` means row r equals waypoint k, `None` means 0.
        let mut targets: Vec<Option<usize>> = Vec::with_capacity(n_con);
        let mut row = n_var;
        let put = |kkt: &mut DMatrix<f64>, row: usize, s: usize, vals: &[f64; NC], sign: f64| {
            for (i, v) in vals.iter().enumerate() {
                kkt[(row, s * NC + i)] += sign * v;
                kkt[(s * NC + i, row)] += sign * v;
            }
        };
        for (s, &ts) in durations.iter().enumerate() {
            put(&mut kkt, row, s, &derivative_row(0.0, 0), 1.0);
            targets.push(Some(s));
            row += 1;
            put(&mut kkt, row, s, &derivative_row(ts, 0), 1.0);
            targets.push(Some(s + 1));
            row += 1;
        }
        // Interior waypoint between segment s (at its end) and s + 1 (at its start).
        for (s, &ts) in durations.iter().enumerate().take(n_seg - 1) {
            for k in 1..=3 {
                put(&mut kkt, row, s, &derivative_row(ts, k), 1.0);
                put(&mut kkt, row, s + 1, &derivative_row(0.0, k), -1.0);
                targets.push(None);
                row += 1;
            }
        }
        for k in 1..=3 {
            put(&mut kkt, row, 0, &derivative_row(0.0, k), 1.0);
            targets.push(None);
            row += 1;
            put(
                &mut kkt,
                row,
                n_seg - 1,
                &derivative_row(durations[n_seg - 1], k),
                1.0,
            );
            targets.push(None);
            row += 1;
        }
        debug_assert_eq!(row, n);

        let kkt_norm_inf = kkt
            .row_iter()
            .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let lu = kkt.clone().lu();
        let mut coeffs = vec![[[0.0; NC]; 3]; n_seg];
        for axis in 0..3 {
            let mut rhs = DVector::<f64>::zeros(n);
            let mut b_scale: f64 = 1.0;
            for (r, t) in targets.iter().enumerate() {
                if let Some(k) = t {
                    let v = mission.waypoints[*k][axis];
                    rhs[n_var + r] = v;
                    b_scale = b_scale.max(v.abs());
                }
            }
            let sol = lu.solve(&rhs).ok_or_else(|| {
                ConfigError::new(
                    "times",
                    "expected a non-singular trajectory KKT system, found a singular one",
                )
            })?;
            // Backward error of the whole KKT solve, and the absolute error of the constraints
            // (waypoints hit, continuity), which is what the trajectory must honour.
            let r = &kkt * &sol - &rhs;
            let backward = r.amax() / (kkt_norm_inf * sol.amax() + rhs.amax());
            let constraint = r.rows(n_var, n_con).amax();
            // Written so that a NaN residual fails the check.
            let accurate =
                sol.iter().all(|v| v.is_finite()) && backward <= 1e-10 && constraint <= 1e-9 * b_scale;
            if !accurate {
                return Err(ConfigError::new(
                    "times",
                    format!(
                        "expected an accurate trajectory KKT solve (axis {axis}), found relative \
                         residual {backward:e} and constraint residual {constraint:e} m"
                    ),
                ));
            }
            for (s, seg) in coeffs.iter_mut().enumerate() {
                seg[axis].copy_from_slice(&sol.as_slice()[s * NC..(s + 1) * NC]);
            }
        }

        let w = |k: usize| {
            Vector3::new(
                mission.waypoints[k][0],
                mission.waypoints[k][1],
                mission.waypoints[k][2],
            )
        };
        Ok(Self {
            first: w(0),
            last: w(n_seg),
            times,
            coeffs,
            horizon: mission.horizon,
        })
    }

    /// Number of polynomial segments (waypoints − 1).
    pub fn num_segments(&self) -> usize {
        self.coeffs.len()
    }

    /// Waypoint times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Time of the first waypoint (s).
    pub fn start_time(&self) -> f64 {
        self.times[0]
    }

    /// Time of the last waypoint (s); the reference hovers from here on.
    pub fn end_time(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Mission horizon (s).
    pub fn horizon(&self) -> f64 {
        self.horizon
    }

    /// Duration of segment `s` (s).
    pub fn segment_duration(&self, s: usize) -> f64 {
        self.times[s + 1] - self.times[s]
    }

    /// Coefficients of segment `s`, `[axis][i]` multiplying `τ^i` (lowest power first, local time).
    pub fn segment_coefficients(&self, s: usize) -> &[[f64; NC]; 3] {
        &self.coeffs[s]
    }

    /// `order`-th time derivative (0 = position, … 4 = snap) of segment `s`'s polynomial at local
    /// time `tau` (not clamped to the segment, so junctions can be checked from both sides).
    pub fn segment_derivatives(&self, s: usize, tau: f64, order: usize) -> Vector3<f64> {
        let c = &self.coeffs[s];
        Vector3::new(
            eval_poly(&c[0], tau, order),
            eval_poly(&c[1], tau, order),
            eval_poly(&c[2], tau, order),
        )
    }

    /// Position, velocity, acceleration and jerk at time `t` (no yaw, no state).
    pub fn sample_translation(&self, t: f64) -> [Vector3<f64>; 4] {
        let z = Vector3::zeros();
        if t.is_nan() || t < self.start_time() {
            return [self.first, z, z, z];
        }
        if t >= self.end_time() {
            return [self.last, z, z, z];
        }
        // Segment s with times[s] <= t < times[s+1].
        let s = self.times.partition_point(|&tk| tk <= t) - 1;
        let tau = t - self.times[s];
        [
            self.segment_derivatives(s, tau, 0),
            self.segment_derivatives(s, tau, 1),
            self.segment_derivatives(s, tau, 2),
            self.segment_derivatives(s, tau, 3),
        ]
    }

    /// Whether the yaw reference is held at time `t` with reference velocity `vel` (the hold rule of §10.4):
    /// ‖v_xy‖ < [`YAW_HOLD_SPEED`] or `t` ≥ [`end_time`](Self::end_time).
    pub fn holds_yaw(&self, t: f64, vel: &Vector3<f64>) -> bool {
        (vel.x * vel.x + vel.y * vel.y).sqrt() < YAW_HOLD_SPEED || t >= self.end_time()
    }

    /// Full reference at time `t`. `held_yaw` is the caller-owned held heading (initially 0):
    /// it is returned (with zero rate and acceleration) when ‖v_xy‖ < [`YAW_HOLD_SPEED`] or
    /// `t` ≥ [`end_time`](Self::end_time), and updated to the tangent heading otherwise.
    /// Does not allocate.
    pub fn sample(&self, t: f64, held_yaw: &mut f64) -> TrajectorySample {
        let [pos, vel, acc, jerk] = self.sample_translation(t);
        let v2 = vel.x * vel.x + vel.y * vel.y;
        let (yaw, yaw_rate, yaw_acc) = if self.holds_yaw(t, &vel) {
            (*held_yaw, 0.0, 0.0)
        } else {
            let yaw = vel.y.atan2(vel.x);
            let rate = (vel.x * acc.y - vel.y * acc.x) / v2;
            let yacc =
                (vel.x * jerk.y - vel.y * jerk.x) / v2 - 2.0 * (vel.x * acc.x + vel.y * acc.y) * rate / v2;
            *held_yaw = yaw;
            (yaw, rate, yacc)
        };
        TrajectorySample {
            pos,
            vel,
            acc,
            jerk,
            yaw,
            yaw_rate,
            yaw_acc,
        }
    }

    /// Peak ‖v‖ and peak ‖a‖ (m/s, m/s²) over `[start_time, end_time]`, sampled every `dt` s
    /// (plus both end points). Stateless; intended for checks and tests.
    pub fn peak_speed_and_acceleration(&self, dt: f64) -> (f64, f64) {
        assert!(dt > 0.0, "dt must be positive");
        let (t0, t1) = (self.start_time(), self.end_time());
        let steps = ((t1 - t0) / dt).ceil() as usize;
        let mut peak_v: f64 = 0.0;
        let mut peak_a: f64 = 0.0;
        for k in 0..=steps {
            let t = (t0 + k as f64 * dt).min(t1);
            // Evaluate the end point from the last polynomial (left limit), not the hover.
            let (v, a) = if t >= t1 {
                let s = self.num_segments() - 1;
                let tau = self.segment_duration(s);
                (
                    self.segment_derivatives(s, tau, 1),
                    self.segment_derivatives(s, tau, 2),
                )
            } else {
                let [_, v, a, _] = self.sample_translation(t);
                (v, a)
            };
            peak_v = peak_v.max(v.norm());
            peak_a = peak_a.max(a.norm());
        }
        (peak_v, peak_a)
    }
}

#[cfg(test)]
mod tests {
    use super::{falling, FALLING};

    #[test]
    fn the_falling_factorial_table_holds_exactly_what_falling_computes() {
        for (k, row) in FALLING.iter().enumerate() {
            for (i, value) in row.iter().enumerate() {
                assert_eq!(value.to_bits(), falling(i, k).to_bits(), "FALLING[{k}][{i}]");
            }
        }
        assert_eq!(FALLING[3][7], 210.0, "d³/dτ³ τ⁷ = 7·6·5 τ⁴");
    }
}
