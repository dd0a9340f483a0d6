//! The η law (16a–e): each case on its own, then η kept in [√δ1, √(η_max − δ3)] over long random runs,
//! both through `Funnel` directly and through the whole controller.
use funnel_mrac::controller::{EtaCase, ExternalReference, Measurement, ReferenceInput};
use funnel_mrac::funnel::Funnel;
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains};
use nalgebra::{Matrix6, Vector3, Vector6};

fn reference_controller() -> Controller {
    Controller::new(&Gains::reference(ControllerKind::Funnel), &Airframe::x8(), None).unwrap()
}

/// A small deterministic generator (xorshift64*), so the "random" runs are reproducible without a dependency.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn vector6(&mut self, scale: f64) -> Vector6<f64> {
        Vector6::from_fn(|_, _| self.uniform(-scale, scale))
    }
}

/// An error along e1 whose weighted norm eᵀMe equals `weighted`.
fn error_with_weighted_norm(funnel: &Funnel, weighted: f64) -> Vector6<f64> {
    let unit = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    unit * (weighted / funnel.m[(0, 0)]).sqrt()
}

fn setup() -> (Funnel, Matrix6<f64>) {
    let controller = reference_controller();
    (controller.funnel().unwrap().clone(), controller.outer_params().p)
}

#[test]
fn case_16e_freezes_eta_when_the_error_is_below_e_min() {
    let (funnel, _) = setup();
    let e = Vector6::repeat(funnel.e_min / 10.0);
    let eta = 0.5 * (funnel.eta_lower + funnel.eta_upper);
    let (rate, case) = funnel.eta_rate(eta, &e, &Vector6::repeat(1.0), 1.0, 3.0);
    assert_eq!(case, EtaCase::Frozen);
    assert_eq!(rate, 0.0);
}

#[test]
fn case_16c_lets_eta_only_rise_at_the_lower_bound() {
    let (funnel, _) = setup();
    let e = Vector6::repeat(0.01);
    for (sigma, expected) in [(0.7, 0.7), (-0.7, 0.0)] {
        let (rate, case) = funnel.eta_rate(funnel.eta_lower, &e, &Vector6::zeros(), 0.2, sigma);
        assert_eq!(case, EtaCase::AtLowerBound);
        assert_eq!(rate, expected, "σ_nom = {sigma}");
    }
}

#[test]
fn case_16d_lets_eta_only_fall_at_the_upper_bound() {
    let (funnel, _) = setup();
    let e = Vector6::repeat(0.01);
    for (sigma, expected) in [(0.7, 0.0), (-0.7, -0.7)] {
        let (rate, case) = funnel.eta_rate(funnel.eta_upper, &e, &Vector6::zeros(), 0.2, sigma);
        assert_eq!(case, EtaCase::AtUpperBound);
        assert_eq!(rate, expected, "σ_nom = {sigma}");
    }
}

#[test]
fn case_16a_near_the_boundary_widens_at_least_as_fast_as_the_error_approaches() {
    let (funnel, p) = setup();
    let eta = 0.5 * (funnel.eta_lower + funnel.eta_upper);
    // Put the error close to the funnel boundary: H just below δ2.
    let e = error_with_weighted_norm(&funnel, funnel.diameter(eta) - 0.5 * funnel.delta2);
    let c = funnel.constraint(eta, &e, &p);
    assert!(c.h > 0.0 && c.h <= funnel.delta2, "H = {}", c.h);
    // The error grows outward: d/dt(eᵀMe) = 2eᵀMė > 0, so (16a) asks η̇ ≤ −eᵀMė/η < 0 (the funnel widens).
    let e_dot = e * 2.0;
    let approach = -(e.transpose() * funnel.m * e_dot)[0] / eta;
    assert!(approach < 0.0);
    let (rate, case) = funnel.eta_rate(eta, &e, &e_dot, c.h, 0.3);
    assert_eq!(case, EtaCase::NearBoundary);
    assert_eq!(rate, approach, "the approach term is the smaller one");
    // With a σ_nom that already widens faster, σ_nom wins.
    let (rate, _) = funnel.eta_rate(eta, &e, &e_dot, c.h, 10.0 * approach);
    assert_eq!(rate, 10.0 * approach);
    // With d/dt(eᵀMe + η²) ≤ 0 kept, H cannot reach zero: check it over one Euler step of size dt.
    let dt = 1e-4;
    let next_eta = funnel.advance_eta(eta, approach, dt);
    let next_e = e + e_dot * dt;
    let next_h = funnel.constraint(next_eta, &next_e, &p).h;
    assert!(
        next_h > 0.0 && (next_h - c.h).abs() < 1e-3,
        "H {} → {next_h}",
        c.h
    );
}

#[test]
fn case_16b_follows_sigma_nom_in_the_interior() {
    let (funnel, p) = setup();
    let eta = 0.5 * (funnel.eta_lower + funnel.eta_upper);
    let e = error_with_weighted_norm(&funnel, 0.1 * funnel.diameter(eta));
    let c = funnel.constraint(eta, &e, &p);
    assert!(c.h > funnel.delta2);
    for sigma in [0.4, -0.4] {
        let (rate, case) = funnel.eta_rate(eta, &e, &Vector6::repeat(5.0), c.h, sigma);
        assert_eq!(case, EtaCase::Nominal);
        assert_eq!(rate, sigma);
    }
}

#[test]
fn xi_changes_sign_at_u_max_and_du_min_bounds_its_denominator() {
    let (funnel, _) = setup();
    assert!(funnel.xi(funnel.u_max - 1.0) > 0.0);
    assert_eq!(funnel.xi(funnel.u_max), 0.0);
    assert!(funnel.xi(funnel.u_max + 1.0) < 0.0);
    // Δu_min keeps the denominator away from zero near u_min.
    let near_u_min = funnel.xi(funnel.u_min + 1e-9);
    assert!((near_u_min - (funnel.u_max - funnel.u_min) / funnel.du_min).abs() < 1e-6);
}

#[test]
fn eta_stays_in_its_bounds_over_long_random_runs_of_the_law() {
    let (funnel, p) = setup();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut seen = std::collections::HashSet::new();
    for run in 0..50 {
        let mut eta = rng.uniform(funnel.eta_lower, funnel.eta_upper);
        for _ in 0..2_000 {
            let e = rng.vector6(0.2) * rng.uniform(0.0, 1.0).powi(4);
            let e_dot = rng.vector6(2.0);
            let c = funnel.constraint(eta, &e, &p);
            let sigma = rng.uniform(-20.0, 20.0);
            let step = rng.uniform(1e-4, 0.05);
            let (rate, case) = funnel.eta_rate(eta, &e, &e_dot, c.h, sigma);
            seen.insert(case as u8);
            eta = funnel.advance_eta(eta, rate, step);
            assert!(
                (funnel.eta_lower..=funnel.eta_upper).contains(&eta),
                "run {run}: η = {eta} left [{}, {}]",
                funnel.eta_lower,
                funnel.eta_upper
            );
        }
    }
    for case in [
        EtaCase::NearBoundary,
        EtaCase::Nominal,
        EtaCase::AtLowerBound,
        EtaCase::AtUpperBound,
        EtaCase::Frozen,
    ] {
        assert!(
            seen.contains(&(case as u8)),
            "{case:?} never fired in the random runs"
        );
    }
}

#[test]
fn eta_stays_in_its_bounds_through_the_controller_under_random_measurements() {
    let mut controller = reference_controller();
    let (lower, upper) = {
        let f = controller.funnel().unwrap();
        (f.eta_lower, f.eta_upper)
    };
    let mut rng = Rng(42);
    let reference = ReferenceInput::External(ExternalReference {
        position: Vector3::new(0.0, 0.0, -1.0),
        velocity: Vector3::zeros(),
        acceleration: Vector3::zeros(),
        yaw: 0.0,
    });
    for k in 0..4_000 {
        let (roll, pitch, yaw) = (
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-3.0, 3.0),
        );
        let q = nalgebra::UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let m = Measurement {
            position: Vector3::new(
                rng.uniform(-0.5, 0.5),
                rng.uniform(-0.5, 0.5),
                rng.uniform(-1.5, -0.5),
            ),
            velocity: Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ),
            quaternion: [q.w, q.i, q.j, q.k],
            omega: Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            ),
        };
        let out = controller.step(&m, &reference, 0.005).unwrap();
        let d = &out.diagnostics;
        assert_eq!(
            d.sigma_nom,
            (d.eta * d.xi).min(d.lambda_sat),
            "tick {k}: σ_nom of eq. (12)"
        );
        assert!(
            d.lambda_sat >= 0.0,
            "the eigenvalue form of λ_sat is clamped at 0"
        );
        let eta = controller.state().eta.unwrap();
        assert!((lower..=upper).contains(&eta), "tick {k}: η = {eta}");
        assert!(out.motor_thrust.iter().all(|t| t.is_finite()));
    }
}
