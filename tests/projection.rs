//! Tests of the continuous convex projection operator, paper eq. (4) and Theorem III.1, with the
//! ellipsoid h of the reference (§5 "Projection").
use funnel_mrac::projection::EllipsoidProjection;
use proptest::prelude::*;

fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

fn norm(x: &[f64]) -> f64 {
    dot(x, x).sqrt()
}

/// `v / ‖v‖`; callers reject near-zero draws with `prop_assume!` first.
fn unit(v: &[f64]) -> Vec<f64> {
    let n = norm(v);
    v.iter().map(|x| x / n).collect()
}

fn scaled(v: &[f64], s: f64) -> Vec<f64> {
    v.iter().map(|x| x * s).collect()
}

/// κ = (1 + ε)/(ε a²): h(θ + δ) = h(θ) + ∇h·δ + κ‖δ‖² exactly (h is quadratic).
fn curvature(p: &EllipsoidProjection) -> f64 {
    let eps = p.epsilon();
    (1.0 + eps) / (eps * p.semi_axis() * p.semi_axis())
}

/// Block sizes 1..=18 (K̂x and Θ̂ have 18 entries, K̂r 9), semi-axes spanning the reference
/// values (30, 2.5, 7.5) and α in (0.05, 0.9) (reference α = 0.1).
fn geometry() -> impl Strategy<Value = (f64, f64, Vec<f64>, Vec<f64>)> {
    (1usize..=18).prop_flat_map(|n| {
        (
            0.5..30.0f64,
            0.05..0.9f64,
            prop::collection::vec(-1.0..1.0f64, n),
            prop::collection::vec(-1.0..1.0f64, n),
        )
    })
}

/// One sinusoid per component: (amplitude in units of a per second, ω in rad/s, phase).
type Sines = Vec<(f64, f64, f64)>;

/// Everything needed for one Theorem III.1 trajectory.
fn trajectory_case() -> impl Strategy<Value = (f64, f64, Vec<f64>, f64, Vec<f64>, f64, Sines)> {
    (1usize..=18).prop_flat_map(|n| {
        (
            0.5..30.0f64,
            0.05..0.9f64,
            prop::collection::vec(-1.0..1.0f64, n),
            0.0..=1.0f64,
            prop::collection::vec(-1.0..1.0f64, n),
            1.0..10.0f64,
            prop::collection::vec((-5.0..5.0f64, 0.5..20.0f64, 0.0..std::f64::consts::TAU), n),
        )
    })
}

/// Forward Euler step size and horizon of the Theorem III.1 test (2000 steps).
const DT: f64 = 1e-3;
const STEPS: usize = 2000;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Theorem III.1: θ̇ = proj(θ, θ_d(t)) with h(θ0) ≤ 1 keeps h(θ(t)) ≤ 1.
    ///
    /// θ0 = r·a·u (r ∈ [0, 1], so h(θ0) ≤ 1), and θ_d(t) = a·(c + b∘sin(ωt + φ)) with a
    /// constant part of 1..10 semi-axes per second (it pushes the state out of the ball within the
    /// 2 s horizon) plus per-component sinusoids of up to 5 semi-axes per second.
    ///
    /// The theorem is about the exact flow; forward Euler leaves the set by O(dt). Two checks:
    ///
    /// * Per step (exact, proven): h is quadratic, so with w the projected velocity
    ///   h(θ + dt·w) = h(θ) + dt ∇h·w + κ dt²‖w‖², κ = (1 + ε)/(εa²). When h(θ) ≤ 1 and
    ///   dt·∇h·θ̇_d ≤ 1 (asserted below), eq. (4) gives h + dt ∇h·w ≤ 1 (∇h·w = (1 − h)∇h·θ̇_d
    ///   when active) and ‖w‖ ≤ ‖θ̇_d‖, hence h_{k+1} ≤ 1 + κ dt²‖θ̇_d‖². Checked with 1e-12 slack
    ///   for rounding.
    /// * Whole trajectory: h ≤ 1 + TOL with TOL = dt·V²/(1 − α²), V = max‖θ̇_d‖/a, i.e. the
    ///   per-step curvature term κ dt²‖θ̇_d‖² accumulated over one second of steps. Excess beyond
    ///   1 is only removed at rate ∝ (h − 1)∇h·θ̇_d, so it settles at O(dt); measured over
    ///   several thousand random cases the worst excess was ≈ 0.2·TOL at dt = 1e-3 and it shrank
    ///   tenfold at dt = 1e-4 (first order, as expected for Euler), so TOL has a 5× margin.
    #[test]
    fn theorem_iii_1_forward_euler_stays_in_omega1(
        (a, alpha, u0, r, cdir, cmag, sines) in trajectory_case()
    ) {
        prop_assume!(norm(&u0) > 1e-3 && norm(&cdir) > 1e-3);
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let n = u0.len();
        let kappa = curvature(&p);
        let mut theta = scaled(&unit(&u0), r * a);
        prop_assert!(p.h(&theta) <= 1.0 + 1e-12);
        let c = scaled(&unit(&cdir), cmag);
        let mut grad = vec![0.0; n];
        let mut v = vec![0.0; n];
        let mut v_max: f64 = 0.0;
        let mut h_max = p.h(&theta);
        for k in 0..STEPS {
            let t = k as f64 * DT;
            for (i, vi) in v.iter_mut().enumerate() {
                let (b, w, phi) = sines[i];
                *vi = a * (c[i] + b * (w * t + phi).sin());
            }
            let v_norm = norm(&v);
            v_max = v_max.max(v_norm / a);
            let h_k = p.h(&theta);
            p.gradient(&theta, &mut grad);
            prop_assert!(DT * dot(&grad, &v) <= 1.0, "step too large for the per-step bound");
            p.project(&theta, &mut v);
            prop_assert!(norm(&v) <= v_norm * (1.0 + 1e-12), "projection must not increase ‖θ̇‖");
            for (th, vi) in theta.iter_mut().zip(&v) {
                *th += DT * vi;
            }
            let h_next = p.h(&theta);
            if h_k <= 1.0 {
                let bound = 1.0 + kappa * DT * DT * v_norm * v_norm + 1e-12;
                prop_assert!(h_next <= bound, "step {}: h {} -> {} > {}", k, h_k, h_next, bound);
            }
            h_max = h_max.max(h_next);
        }
        let tol = DT * v_max * v_max / (1.0 - alpha * alpha);
        prop_assert!(h_max <= 1.0 + tol, "max h = {} > 1 + {}", h_max, tol);
    }

    /// Inside the inner ellipsoid (h ≤ 0) eq. (4) is the identity, bit for bit.
    #[test]
    fn identity_where_h_nonpositive((a, alpha, u, v) in geometry(), r in 0.0..0.999f64) {
        prop_assume!(norm(&u) > 1e-3);
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let theta = scaled(&unit(&u), r * alpha * a);
        prop_assert!(p.h(&theta) <= 0.0);
        let v_in = scaled(&v, 100.0 * a);
        let mut v_out = v_in.clone();
        prop_assert!(!p.project(&theta, &mut v_out));
        prop_assert_eq!(v_out, v_in);
    }

    /// On the boundary h = 1 an outward θ̇ (∇h·θ̇ > 0) loses exactly its normal component:
    /// ∇h·proj ≈ 0 and the tangential part is kept.
    #[test]
    fn boundary_removes_outward_normal_component((a, alpha, u, v) in geometry()) {
        prop_assume!(norm(&u) > 1e-3);
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let n_hat = unit(&u);
        let theta = scaled(&n_hat, a);
        prop_assert!((p.h(&theta) - 1.0).abs() < 1e-12);
        let mut grad = vec![0.0; theta.len()];
        p.gradient(&theta, &mut grad);
        let mut v_in = scaled(&v, 10.0 * a);
        let g = dot(&grad, &v_in);
        prop_assume!(g.abs() > 1e-6 * norm(&grad) * norm(&v_in));
        if g < 0.0 {
            v_in = scaled(&v_in, -1.0);
        }
        let mut v_out = v_in.clone();
        prop_assert!(p.project(&theta, &mut v_out), "projection must be active");
        let scale = norm(&grad) * norm(&v_in);
        prop_assert!(dot(&grad, &v_out).abs() <= 1e-12 * scale, "∇h·proj = {}", dot(&grad, &v_out));
        // Expected: the tangential part v − (n̂·v) n̂.
        let vn = dot(&n_hat, &v_in);
        for i in 0..theta.len() {
            let expected = v_in[i] - vn * n_hat[i];
            prop_assert!((v_out[i] - expected).abs() <= 1e-12 * norm(&v_in));
        }
    }

    /// On the boundary an inward (or tangential) θ̇ is left unchanged.
    #[test]
    fn boundary_leaves_inward_rate_unchanged((a, alpha, u, v) in geometry()) {
        prop_assume!(norm(&u) > 1e-3);
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let theta = scaled(&unit(&u), a);
        let mut v_in = scaled(&v, 10.0 * a);
        if dot(&theta, &v_in) > 0.0 {
            v_in = scaled(&v_in, -1.0);
        }
        let mut v_out = v_in.clone();
        prop_assert!(!p.project(&theta, &mut v_out));
        prop_assert_eq!(v_out, v_in);
    }

    /// Between the shells (0 < h < 1) the outward normal rate is scaled by (1 − h): eq. (4)
    /// blends continuously from the identity (h = 0) to full removal (h = 1).
    #[test]
    fn between_shells_normal_rate_scaled_by_one_minus_h(
        (a, alpha, u, v) in geometry(), s in 0.01..0.99f64
    ) {
        prop_assume!(norm(&u) > 1e-3);
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let radius = a * (alpha + s * (1.0 - alpha));
        let theta = scaled(&unit(&u), radius);
        let h = p.h(&theta);
        prop_assert!(h > 0.0 && h < 1.0);
        let mut grad = vec![0.0; theta.len()];
        p.gradient(&theta, &mut grad);
        let mut v_in = v.clone();
        let g = dot(&grad, &v_in);
        prop_assume!(g.abs() > 1e-6 * norm(&grad) * norm(&v_in));
        if g < 0.0 {
            v_in = scaled(&v_in, -1.0);
        }
        let mut v_out = v_in.clone();
        prop_assert!(p.project(&theta, &mut v_out));
        let expected = (1.0 - h) * dot(&grad, &v_in);
        prop_assert!((dot(&grad, &v_out) - expected).abs() <= 1e-12 * norm(&grad) * norm(&v_in));
    }

    /// h = −1/ε at the centre, 0 on the sphere of radius αa, 1 on the sphere of radius a.
    #[test]
    fn h_level_sets((a, alpha, u, _v) in geometry()) {
        prop_assume!(norm(&u) > 1e-3);
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let n_hat = unit(&u);
        prop_assert!((p.h(&vec![0.0; u.len()]) + 1.0 / p.epsilon()).abs() < 1e-12);
        prop_assert!(p.h(&scaled(&n_hat, alpha * a)).abs() < 1e-12);
        prop_assert!((p.h(&scaled(&n_hat, a)) - 1.0).abs() < 1e-12);
    }

    /// ∇h agrees with a central finite difference of h (exact for a quadratic up to rounding).
    #[test]
    fn gradient_matches_finite_difference((a, alpha, u, _v) in geometry(), r in 0.0..1.5f64) {
        let p = EllipsoidProjection::new(a, alpha).unwrap();
        let theta = scaled(&u, r * a);
        let mut grad = vec![0.0; u.len()];
        p.gradient(&theta, &mut grad);
        let step = 1e-4 * a;
        for i in 0..u.len() {
            let mut plus = theta.clone();
            let mut minus = theta.clone();
            plus[i] += step;
            minus[i] -= step;
            let fd = (p.h(&plus) - p.h(&minus)) / (2.0 * step);
            prop_assert!((fd - grad[i]).abs() <= 1e-6 * (1.0 + grad[i].abs()), "∂h/∂θ{} fd {} vs {}", i, fd, grad[i]);
        }
    }
}

/// A constant outward θ_d drives the block onto the boundary and holds it there: h → 1 from
/// below, never beyond the Euler tolerance, with the projection active at the end.
#[test]
fn constant_outward_push_saturates_at_boundary() {
    // The reference K̂x block: 18 entries, a = 30, α = 0.1.
    let p = EllipsoidProjection::new(30.0, 0.1).unwrap();
    let mut theta = vec![0.0; 18];
    let push: Vec<f64> = (0..18)
        .map(|i| 5.0 * 30.0 * if i % 2 == 0 { 1.0 } else { -0.5 })
        .collect();
    let mut v = vec![0.0; 18];
    let mut active = false;
    for _ in 0..STEPS {
        v.copy_from_slice(&push);
        active = p.project(&theta, &mut v);
        for (th, vi) in theta.iter_mut().zip(&v) {
            *th += DT * vi;
        }
        assert!(p.h(&theta) <= 1.0 + 1e-6, "h = {}", p.h(&theta));
    }
    assert!(active, "the projection should be active at the boundary");
    assert!(
        p.h(&theta) > 0.999,
        "h = {} should have converged to the boundary",
        p.h(&theta)
    );
}

#[test]
fn reference_blocks_have_epsilon_99() {
    for a in [30.0, 2.5, 7.5] {
        let p = EllipsoidProjection::new(a, 0.1).unwrap();
        assert_eq!(p.semi_axis(), a);
        assert_eq!(p.alpha(), 0.1);
        assert!((p.epsilon() - 99.0).abs() < 1e-12);
    }
}

#[test]
fn invalid_constructor_arguments_are_rejected() {
    for a in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let err = EllipsoidProjection::new(a, 0.1).expect_err("invalid semi-axis accepted");
        assert!(err.contains("semi_axis"), "message should name semi_axis: {err}");
    }
    for alpha in [0.0, 1.0, -0.1, 1.5, f64::NAN, f64::INFINITY] {
        let err = EllipsoidProjection::new(30.0, alpha).expect_err("invalid alpha accepted");
        assert!(err.contains("alpha"), "message should name alpha: {err}");
    }
}

#[test]
fn serde_round_trip_and_validation() {
    let p = EllipsoidProjection::new(7.5, 0.1).unwrap();
    let json = serde_json::to_string(&p).unwrap();
    assert_eq!(json, r#"{"semi_axis":7.5,"alpha":0.1}"#);
    let back: EllipsoidProjection = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);
    let bad = serde_json::from_str::<EllipsoidProjection>(r#"{"semi_axis":7.5,"alpha":1.0}"#);
    assert!(bad.unwrap_err().to_string().contains("alpha"));
    let bad = serde_json::from_str::<EllipsoidProjection>(r#"{"semi_axis":-2.0,"alpha":0.1}"#);
    assert!(bad.unwrap_err().to_string().contains("semi_axis"));
}

#[test]
#[should_panic(expected = "theta has 3 entries but theta_dot has 2")]
fn project_length_mismatch_panics() {
    let p = EllipsoidProjection::new(1.0, 0.5).unwrap();
    p.project(&[1.0, 0.0, 0.0], &mut [0.0, 1.0]);
}

#[test]
#[should_panic(expected = "theta has 2 entries but out has 3")]
fn gradient_length_mismatch_panics() {
    let p = EllipsoidProjection::new(1.0, 0.5).unwrap();
    p.gradient(&[1.0, 0.0], &mut [0.0; 3]);
}

#[test]
fn confine_pulls_an_outside_point_radially_onto_the_bound_and_leaves_inside_points_alone() {
    let p = EllipsoidProjection::new(2.0, 0.1).unwrap();
    let mut outside = [3.0, 4.0, 0.0];
    assert!(p.confine(&mut outside));
    assert!((p.h(&outside) - 1.0).abs() < 1e-12, "h = {}", p.h(&outside));
    assert!((outside[0] / outside[1] - 0.75).abs() < 1e-12, "direction kept");
    let mut inside = [0.5, -1.0, 1.2];
    let before = inside;
    assert!(!p.confine(&mut inside));
    assert_eq!(inside, before);
}
