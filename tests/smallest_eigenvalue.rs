//! λ_sat's warm-started smallest eigenvalue against nalgebra's full symmetric eigen-solve: random symmetric
//! matrices (warm starts good, poor and absent; repeated and clustered smallest eigenvalues) and the λ_sat
//! matrices of recorded funnel flights, each tick warm-started from the last as the controller does.

use funnel_mrac::controller::ReferenceInput;
use funnel_mrac::funnel::FunnelConstraint;
use funnel_mrac::symmetric::{smallest_eigenpair, CHOLESKY_ROUNDING_RTOL, SMALLEST_EIGENVALUE_RTOL};
use funnel_mrac::{Airframe, Controller, ControllerKind, Gains, Mission, DEFAULT_MISSION};
use nalgebra::{Matrix6, Vector6};
use support::RigidBody;

/// The proven bound of the fast path plus the rounding of ρ and of the full solve (both ≈ 1e-15‖A‖_F).
const BOUND_RTOL: f64 = SMALLEST_EIGENVALUE_RTOL + CHOLESKY_ROUNDING_RTOL + 1e-14;

fn full_solve_min(a: &Matrix6<f64>) -> f64 {
    a.symmetric_eigenvalues().min()
}

/// Worst |fast − full| / ‖A‖_F seen, and how many answers the certified path gave.
#[derive(Default)]
struct Agreement {
    worst_rtol: f64,
    worst_relative_to_lambda: f64,
    certified: usize,
    total: usize,
}

impl Agreement {
    fn check(&mut self, what: &str, a: &Matrix6<f64>, warm: Option<&Vector6<f64>>) -> Vector6<f64> {
        let fast = smallest_eigenpair(a, warm);
        let full = full_solve_min(a);
        let scale = a.norm();
        let rtol = (fast.value - full).abs() / scale;
        assert!(
            rtol <= BOUND_RTOL,
            "{what}: fast {} vs full {full}: |Δ|/‖A‖_F = {rtol:e} > {BOUND_RTOL:e}",
            fast.value
        );
        let residual = (a * fast.vector - fast.vector * fast.value).norm() / scale;
        assert!(residual < 1e-6, "{what}: eigenvector residual {residual:e}");
        self.worst_rtol = self.worst_rtol.max(rtol);
        if full != 0.0 {
            self.worst_relative_to_lambda = self
                .worst_relative_to_lambda
                .max((fast.value - full).abs() / full.abs());
        }
        self.certified += usize::from(fast.certified);
        self.total += 1;
        fast.vector
    }
}

/// splitmix64 uniform in [−1, 1).
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn symmetric(&mut self, scale: f64) -> Matrix6<f64> {
        let m = Matrix6::from_fn(|_, _| self.next() * scale);
        (m + m.transpose()) * 0.5
    }

    /// Q diag(λ) Qᵀ with a random orthogonal Q: a chosen spectrum.
    fn with_spectrum(&mut self, spectrum: [f64; 6]) -> Matrix6<f64> {
        let q = Matrix6::from_fn(|_, _| self.next()).qr().q();
        q * Matrix6::from_diagonal(&Vector6::from(spectrum)) * q.transpose()
    }
}

#[test]
fn random_symmetric_matrices_agree_with_the_full_solve() {
    let mut stream = Stream(17);
    let mut agreement = Agreement::default();
    for k in 0..1500 {
        let scale = 10f64.powi(k % 13 - 6);
        let a = stream.symmetric(scale);
        // No warm start, a random one, and the exact eigenvector of a neighbouring matrix (as in flight).
        agreement.check("cold", &a, None);
        let random = Vector6::from_fn(|_, _| stream.next());
        agreement.check("random start", &a, Some(&random));
        let neighbour = a + stream.symmetric(scale * 1e-3);
        let start = smallest_eigenpair(&neighbour, None).vector;
        agreement.check("neighbour start", &a, Some(&start));
    }
    eprintln!(
        "random: worst |Δλ|/‖A‖_F {:e}, worst |Δλ|/|λ| {:e}, certified {}/{}",
        agreement.worst_rtol, agreement.worst_relative_to_lambda, agreement.certified, agreement.total
    );
    // The fast path must actually be taken from a good start (a third of the cases at least).
    assert!(
        agreement.certified * 3 >= agreement.total,
        "{} of {}",
        agreement.certified,
        agreement.total
    );
}

#[test]
fn repeated_and_clustered_smallest_eigenvalues_agree() {
    let mut stream = Stream(99);
    let mut agreement = Agreement::default();
    for spectrum in [
        [-2.0, -2.0, 1.0, 3.0, 4.0, 5.0],
        [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        [-1.0, -1.0 + 1e-10, 0.5, 0.5, 2.0, 7.0],
        [0.0, 1e-14, 1.0, 2.0, 3.0, 4.0],
        [-5.0, 1e-3, 1e-3, 2.0, 2.0, 9.0],
    ] {
        for _ in 0..50 {
            let a = stream.with_spectrum(spectrum);
            let start = smallest_eigenpair(&(a + stream.symmetric(1e-4)), None).vector;
            agreement.check("clustered", &a, Some(&start));
            let random = Vector6::from_fn(|_, _| stream.next());
            agreement.check("clustered, random start", &a, Some(&random));
        }
    }
    assert!(agreement.certified > 0);
}

#[test]
fn recorded_funnel_flights_agree_tick_by_tick() {
    for extra_mass in [0.0, 0.6] {
        let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
        let mut controller = Controller::new(
            &Gains::reference(ControllerKind::Funnel),
            &Airframe::x8(),
            Some(&mission),
        )
        .unwrap();
        let mut plant = RigidBody::x8(2.025);
        plant.external_force.z = extra_mass * 9.80665;
        let mut agreement = Agreement::default();
        let mut warm: Option<Vector6<f64>> = None;
        for k in 0..4300 {
            let out = controller
                .step(&plant.measurement(), &ReferenceInput::Mission, 0.005)
                .unwrap();
            let d = &out.diagnostics;
            let constraint = FunnelConstraint {
                h: d.constraint,
                weighted_error: d.weighted_error,
                v_e: d.v_e,
            };
            let (funnel, params) = (controller.funnel().unwrap(), controller.outer_params());
            let a = funnel.lambda_sat_matrix(&d.error, &constraint, &params.p, &params.q);
            warm = Some(agreement.check(&format!("payload {extra_mass} kg, tick {k}"), &a, warm.as_ref()));
            plant.advance(&out.motor_thrust, 0.005, 5);
        }
        eprintln!(
            "flight (payload {extra_mass} kg): worst |Δλ|/‖A‖_F {:e}, worst |Δλ|/|λ| {:e}, certified {}/{}",
            agreement.worst_rtol, agreement.worst_relative_to_lambda, agreement.certified, agreement.total
        );
        // Tick to tick the matrix moves little: all but a handful of ticks must take the fast path.
        assert!(
            agreement.certified * 100 >= agreement.total * 99,
            "{} of {}",
            agreement.certified,
            agreement.total
        );
    }
}

/// The controller's λ_sat (warm-started from its state, with the clamp shortcut) against λ_sat from the full
/// solve on the same tick's inputs, over the recorded flights: within the proven bound mapped through
/// λ_sat = H(λ_min − ν)/(2λmax(P)η).
#[test]
fn controller_lambda_sat_matches_the_full_solve_in_flight() {
    for extra_mass in [0.0, 0.6] {
        let mission = Mission::from_json_str(DEFAULT_MISSION).unwrap();
        let mut controller = Controller::new(
            &Gains::reference(ControllerKind::Funnel),
            &Airframe::x8(),
            Some(&mission),
        )
        .unwrap();
        let mut plant = RigidBody::x8(2.025);
        plant.external_force.z = extra_mass * 9.80665;
        let lambda_max_p = controller.outer_params().p.symmetric_eigenvalues().max();
        let (mut worst, mut clamped, mut positive) = (0.0f64, 0, 0);
        for k in 0..4300 {
            let out = controller
                .step(&plant.measurement(), &ReferenceInput::Mission, 0.005)
                .unwrap();
            let d = &out.diagnostics;
            let constraint = FunnelConstraint {
                h: d.constraint,
                weighted_error: d.weighted_error,
                v_e: d.v_e,
            };
            let (funnel, params) = (controller.funnel().unwrap(), controller.outer_params());
            let full = funnel.lambda_sat(d.eta, &d.error, &constraint, &params.p, &params.q, None);
            let a = funnel.lambda_sat_matrix(&d.error, &constraint, &params.p, &params.q);
            let bound = BOUND_RTOL * a.norm() * d.constraint.abs() / (2.0 * lambda_max_p * d.eta);
            let diff = (d.lambda_sat - full.value).abs();
            assert!(
                diff <= bound,
                "payload {extra_mass} kg, tick {k}: λ_sat {} vs full solve {} (bound {bound:e})",
                d.lambda_sat,
                full.value
            );
            worst = worst.max(diff);
            if full.value == 0.0 {
                clamped += 1;
            } else {
                positive += 1;
            }
            plant.advance(&out.motor_thrust, 0.005, 5);
        }
        eprintln!("controller λ_sat (payload {extra_mass} kg): worst |Δ| {worst:e}, clamped {clamped}, positive {positive}");
        assert!(positive > 0, "the flight must exercise λ_sat > 0 too");
    }
}
