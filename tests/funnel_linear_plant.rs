//! The outer loop closed on a linear test plant of the paper's class (eq. 1):
//!   ṗ = v + ξ_d(t),   m v̇ = Λ μ + m Θᵀx,
//! with an unknown input effectiveness Λ, a matched uncertainty Θᵀx and a bounded unmatched disturbance ξ_d
//! (‖ξ_d‖ < ξ̄_d of the gains). μ is the controller's virtual force after the safety mechanism (gravity is
//! cancelled by construction, so the attitude loop plays no part here). The mission is the paper's lemniscate.
use funnel_mrac::controller::{Diagnostics, EtaCase, Measurement, ReferenceInput};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use nalgebra::{Matrix3, Vector3};

const H: f64 = 0.005;
const SUBSTEPS: usize = 5;

struct LinearPlant {
    mass: f64,
    lambda: Matrix3<f64>,
    /// Θᵀ acting on v (per unit mass).
    theta_v: Matrix3<f64>,
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    time: f64,
}

impl LinearPlant {
    fn new(mass: f64) -> Self {
        Self {
            mass,
            lambda: Matrix3::from_diagonal(&Vector3::new(0.8, 0.9, 0.85)),
            theta_v: Matrix3::new(0.0, 0.5, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.3),
            position: Vector3::new(0.0293, 0.0, -0.049),
            velocity: Vector3::zeros(),
            time: 0.0,
        }
    }

    /// ‖ξ_d‖ ≤ 0.008 < ξ̄_d = 0.01.
    fn disturbance(t: f64) -> Vector3<f64> {
        Vector3::new((1.3 * t).sin(), (0.7 * t).cos(), (2.1 * t).sin()) * (0.008 / 3f64.sqrt())
    }

    fn measurement(&self) -> Measurement {
        Measurement {
            position: self.position,
            velocity: self.velocity,
            quaternion: [1.0, 0.0, 0.0, 0.0],
            omega: Vector3::zeros(),
        }
    }

    fn advance(&mut self, mu: &Vector3<f64>) {
        let dt = H / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let acc = self.lambda * mu / self.mass + self.theta_v * self.velocity;
            self.velocity += acc * dt;
            self.position += (self.velocity + Self::disturbance(self.time)) * dt;
            self.time += dt;
        }
    }
}

struct Run {
    diagnostics: Vec<Diagnostics>,
    /// max over the run of h(θ) per projection set (K̂x, K̂r, Θ̂).
    max_projection_h: [f64; 3],
}

fn fly(gains: &Gains, duration: f64) -> Run {
    let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
    let mut controller = Controller::new(gains, &Airframe::x8(), Some(&mission)).unwrap();
    let mut plant = LinearPlant::new(gains.vehicle.mass);
    let mut diagnostics = Vec::new();
    let mut max_projection_h = [f64::NEG_INFINITY; 3];
    for _ in 0..(duration / H).round() as usize {
        let out = controller
            .step(&plant.measurement(), &ReferenceInput::Mission, H)
            .unwrap();
        plant.advance(&out.diagnostics.mu);
        let g = &controller.state().outer.gains;
        let sets = controller.outer_params().law.projections();
        for (max, (set, block)) in max_projection_h.iter_mut().zip(sets.iter().zip([
            g.kx.as_slice(),
            g.kr.as_slice(),
            g.theta.as_slice(),
        ])) {
            *max = max.max(set.h(block));
        }
        diagnostics.push(out.diagnostics);
    }
    Run {
        diagnostics,
        max_projection_h,
    }
}

fn rms_error(run: &Run) -> f64 {
    let n = run.diagnostics.len() as f64;
    (run.diagnostics.iter().map(|d| d.error_norm.powi(2)).sum::<f64>() / n).sqrt()
}

#[test]
fn funnel_keeps_h_positive_and_gains_in_their_sets_and_contracts_with_input_margin() {
    let run = fly(&Gains::reference(ControllerKind::Funnel), 21.5);
    let min_h = run
        .diagnostics
        .iter()
        .map(|d| d.constraint)
        .fold(f64::INFINITY, f64::min);
    let min_xi = run.diagnostics.iter().map(|d| d.xi).fold(f64::INFINITY, f64::min);
    eprintln!(
        "funnel/linear plant: min H {min_h:.4}, rms ‖e‖ {:.4}, min ξ {min_xi:.3}, max h(θ) {:?}",
        rms_error(&run),
        run.max_projection_h
    );
    for (k, d) in run.diagnostics.iter().enumerate() {
        assert!(
            d.constraint > 0.0,
            "H = {} at t = {:.3}",
            d.constraint,
            k as f64 * H
        );
        assert!(
            d.weighted_error < d.diameter,
            "eᵀMe ≥ η_max − η² at t = {:.3}",
            k as f64 * H
        );
    }
    for (name, h) in ["K̂x", "K̂r", "Θ̂"].iter().zip(run.max_projection_h) {
        assert!(h <= 1.0 + 1e-9, "{name} left its projection set: h = {h}");
    }
    // The reference u_max (45 N) leaves margin over the whole mission (ξ > 0), so the funnel tightens.
    assert!(min_xi > 0.0);
    let first = run.diagnostics.first().unwrap().diameter;
    let last = run.diagnostics.last().unwrap().diameter;
    assert!(
        last < 0.8 * first,
        "funnel diameter {first:.4} → {last:.4}: expected it to contract"
    );
    assert!(run.diagnostics.iter().any(|d| d.eta_case == EtaCase::Nominal));
}

#[test]
fn funnel_widens_while_the_thrust_is_above_u_max() {
    let mut gains = Gains::reference(ControllerKind::Funnel);
    // Hover needs m·g ≈ 19.9 N; the lemniscate's turns need up to ≈ 22.5 N. With u_max = 21 N, ξ < 0 in the turns.
    gains.funnel.as_mut().unwrap().u_max = 21.0;
    let run = fly(&gains, 21.5);
    let saturated: Vec<&Diagnostics> = run
        .diagnostics
        .iter()
        .filter(|d| d.xi < 0.0 && d.eta_case == EtaCase::Nominal)
        .collect();
    assert!(
        saturated.len() > 20,
        "only {} ticks with ξ < 0 in the interior",
        saturated.len()
    );
    assert!(
        saturated.iter().all(|d| d.eta_dot < 0.0),
        "with ξ < 0 the η law must lower η (widen the funnel)"
    );
    let widest = run.diagnostics.iter().map(|d| d.diameter).fold(0.0, f64::max);
    let unconstrained = fly(&Gains::reference(ControllerKind::Funnel), 21.5);
    let widest_unconstrained = unconstrained
        .diagnostics
        .iter()
        .map(|d| d.diameter)
        .fold(0.0, f64::max);
    let mean_diameter =
        |r: &Run| r.diagnostics.iter().map(|d| d.diameter).sum::<f64>() / r.diagnostics.len() as f64;
    eprintln!(
        "u_max 21 N: widest {widest:.4}, mean {:.4}; u_max 45 N: widest {widest_unconstrained:.4}, mean {:.4}",
        mean_diameter(&run),
        mean_diameter(&unconstrained)
    );
    assert!(mean_diameter(&run) > mean_diameter(&unconstrained));
    assert!(
        run.diagnostics.iter().all(|d| d.constraint > 0.0),
        "H must stay positive"
    );
}

#[test]
fn classical_counterpart_runs_on_the_same_plant() {
    let funnel = fly(&Gains::reference(ControllerKind::Funnel), 21.5);
    let classical = fly(&Gains::reference(ControllerKind::Classical), 21.5);
    eprintln!(
        "linear plant rms ‖e‖: funnel {:.4}, classical {:.4}",
        rms_error(&funnel),
        rms_error(&classical)
    );
    assert!(classical
        .diagnostics
        .iter()
        .all(|d| d.constraint == 1.0 && d.eta_case == EtaCase::Inactive));
    for (name, h) in ["K̂x", "K̂r", "Θ̂"].iter().zip(classical.max_projection_h) {
        assert!(h <= 1.0 + 1e-9, "{name} left its projection set: h = {h}");
    }
    let max_error = classical
        .diagnostics
        .iter()
        .map(|d| d.error_norm)
        .fold(0.0, f64::max);
    assert!(
        max_error.is_finite() && max_error < 0.5,
        "classical max ‖e‖ {max_error}"
    );
}

#[test]
fn gains_stay_in_small_projection_sets_when_the_projection_is_active() {
    let mut gains = Gains::reference(ControllerKind::Funnel);
    let projection = &mut gains.outer.projection;
    projection.semi_axis_kx = 0.05;
    projection.semi_axis_kr = 0.02;
    projection.semi_axis_theta = 0.05;
    let run = fly(&gains, 21.5);
    let active = |pick: fn(&Diagnostics) -> bool| run.diagnostics.iter().filter(|d| pick(d)).count();
    let counts = [
        active(|d| d.outer_projection.kx),
        active(|d| d.outer_projection.kr),
        active(|d| d.outer_projection.theta),
    ];
    eprintln!(
        "small sets: projection active {counts:?} ticks, max h(θ) {:?}",
        run.max_projection_h
    );
    for ((name, h), count) in ["K̂x", "K̂r", "Θ̂"].iter().zip(run.max_projection_h).zip(counts) {
        assert!(count > 0, "the {name} projection never acted");
        // Theorem III.1 holds for the flow; forward Euler may overshoot h = 1 by O(step), not more.
        assert!(h <= 1.0 + 1e-3, "{name} left its projection set: h = {h}");
    }
    // No claim on H here: sets this small exclude the ideal gains, which Theorem IV.1 assumes inside Ω.
    assert!(run.diagnostics.iter().all(|d| d.mu.iter().all(|m| m.is_finite())));
}
