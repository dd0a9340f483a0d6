//! Continuous convex projection operator, eq. (4).
//!
//! The adaptive laws (paper eq. (20), reference §5) pass each flattened gain block (K̂x with 18
//! entries, K̂r with 9, Θ̂ with 18) through proj(θ, θ̇) so that, by Theorem III.1, a block that
//! starts in Ω₁ = {h ≤ 1} stays there: the gains cannot drift. The convex function is the
//! ellipsoid (here a ball, one semi-axis per block) of the reference:
//!
//! h(θ) = ((1 + ε) θᵀSθ − 1)/ε,  S = I/a²,  ε = 1/α² − 1,
//!
//! so h = −1/ε at θ = 0, h = 0 on the sphere of radius αa (the operator is the identity inside)
//! and h = 1 on the sphere of radius a (the hard bound). ∇h = 2(1 + ε)/ε · Sθ.
//!
//! [`EllipsoidProjection::project`] runs every control step, so it does not allocate and makes a
//! single pass over the data to get the two dot products it needs.
use serde::{Deserialize, Serialize};

/// Relative slack on ‖θ‖² in [`EllipsoidProjection::check_contains`]: the rounding of `confine`'s scale
/// factor and of the sum of squares, a few ε each (1e-12 ≫ 45 ε for the 18-entry blocks).
const CONTAINMENT_TOLERANCE: f64 = 1e-12;

/// Projection onto the ellipsoid family of the reference (centre 0, one semi-axis a, inner ratio α).
///
/// Deserialisation goes through [`EllipsoidProjection::new`], so a configuration file cannot
/// produce an operator with an invalid a or α.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EllipsoidProjectionParams")]
pub struct EllipsoidProjection {
    semi_axis: f64,
    alpha: f64,
}

/// Unvalidated serialised form of [`EllipsoidProjection`] (same field names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EllipsoidProjectionParams {
    pub semi_axis: f64,
    pub alpha: f64,
}

impl TryFrom<EllipsoidProjectionParams> for EllipsoidProjection {
    type Error = String;
    fn try_from(p: EllipsoidProjectionParams) -> Result<Self, String> {
        Self::new(p.semi_axis, p.alpha)
    }
}

impl EllipsoidProjection {
    /// Builds the operator for the outer semi-axis `semi_axis` = a (where h = 1) and the ratio
    /// `alpha` = α of the inner semi-axis αa (where h = 0).
    ///
    /// Errors when a is not finite and strictly positive (S = I/a² would not define a bounded
    /// set), or α is not strictly between 0 and 1 (ε = 1/α² − 1 must be finite and positive so
    /// that the inner set {h ≤ 0} is non-empty and strictly inside {h ≤ 1}).
    pub fn new(semi_axis: f64, alpha: f64) -> Result<Self, String> {
        if !(semi_axis.is_finite() && semi_axis > 0.0) {
            return Err(format!(
                "projection semi_axis must be finite and > 0 (the bound set {{h <= 1}} is the ball of radius semi_axis), got {semi_axis}"
            ));
        }
        if !(alpha > 0.0 && alpha < 1.0) {
            return Err(format!(
                "projection alpha must satisfy 0 < alpha < 1 (epsilon = 1/alpha^2 - 1 must be finite and > 0, so the identity region of radius alpha*semi_axis lies strictly inside the bound), got {alpha}"
            ));
        }
        Ok(Self { semi_axis, alpha })
    }

    /// Outer semi-axis a (h = 1 there).
    pub fn semi_axis(&self) -> f64 {
        self.semi_axis
    }

    /// Ratio α of the inner semi-axis αa (h = 0 there).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// ε = 1/α² − 1 (99 for the reference α = 0.1).
    pub fn epsilon(&self) -> f64 {
        1.0 / (self.alpha * self.alpha) - 1.0
    }

    /// h as a function of θᵀθ.
    #[inline]
    fn h_from_norm_sq(&self, norm_sq: f64) -> f64 {
        let eps = self.epsilon();
        ((1.0 + eps) * norm_sq / (self.semi_axis * self.semi_axis) - 1.0) / eps
    }

    /// h(θ) = ((1 + ε) θᵀθ/a² − 1)/ε.
    pub fn h(&self, theta: &[f64]) -> f64 {
        self.h_from_norm_sq(theta.iter().map(|t| t * t).sum())
    }

    /// Writes ∇h(θ) = 2(1 + ε)/(ε a²) · θ into `out`.
    ///
    /// Panics if `out.len() != theta.len()`.
    pub fn gradient(&self, theta: &[f64], out: &mut [f64]) {
        assert_eq!(
            theta.len(),
            out.len(),
            "EllipsoidProjection::gradient: theta has {} entries but out has {}",
            theta.len(),
            out.len()
        );
        let eps = self.epsilon();
        let c = 2.0 * (1.0 + eps) / (eps * self.semi_axis * self.semi_axis);
        for (o, t) in out.iter_mut().zip(theta) {
            *o = c * t;
        }
    }

    /// Pulls θ back onto the bound sphere ‖θ‖ = a (h = 1) when a discrete update has carried it outside.
    ///
    /// Theorem III.1 keeps h ≤ 1 for the continuous flow; forward Euler at the controller rate can step past
    /// the bound when the rate is large (small sets, H near 0), and outside it the correction h∇h(∇h·θ̇)/‖∇h‖²
    /// of eq. (4) over-corrects by the factor h > 1, so the gains then oscillate outward without bound. The
    /// radial pull-back is the Euclidean projection onto the ball, so it restores exactly the invariant the
    /// theorem relies on; it never acts while the flow stays inside (the reference gains never reach it).
    /// Returns true when it acted.
    pub fn confine(&self, theta: &mut [f64]) -> bool {
        let norm_sq: f64 = theta.iter().map(|t| t * t).sum();
        let bound_sq = self.semi_axis * self.semi_axis;
        if norm_sq > bound_sq {
            let scale = (bound_sq / norm_sq).sqrt();
            theta.iter_mut().for_each(|t| *t *= scale);
            true
        } else {
            false
        }
    }

    /// Whether θ lies in the bound set {h ≤ 1} (‖θ‖ ≤ a) that [`Self::confine`] keeps every gain block in;
    /// `Err` says by how much it does not. The tolerance admits what `confine` itself leaves: its rescaling
    /// can end a few ulps outside the sphere.
    pub fn check_contains(&self, theta: &[f64]) -> Result<(), String> {
        let norm_sq: f64 = theta.iter().map(|t| t * t).sum();
        let bound_sq = self.semi_axis * self.semi_axis;
        if norm_sq <= bound_sq * (1.0 + CONTAINMENT_TOLERANCE) {
            Ok(())
        } else {
            Err(format!(
                "must lie inside its projection set ‖·‖ <= semi_axis = {} (h <= 1, Theorem III.1), its norm is {}",
                self.semi_axis,
                norm_sq.sqrt()
            ))
        }
    }

    /// Applies eq. (4) in place: if h(θ) > 0 and ∇h·θ̇ > 0, then
    /// θ̇ ← θ̇ − h ∇h (∇h·θ̇)/‖∇h‖²; otherwise θ̇ is left unchanged.
    ///
    /// Returns true when the correction was applied ("projection active").
    ///
    /// Because ∇h = c θ with c = 2(1 + ε)/(ε a²) > 0, the correction reduces to
    /// θ̇ ← θ̇ − h θ (θ·θ̇)/(θ·θ) and the condition ∇h·θ̇ > 0 to θ·θ̇ > 0; h > 0 implies
    /// θ·θ > (αa)² > 0, so there is no division by zero. No allocation; one pass for θ·θ and
    /// θ·θ̇, one pass for the update.
    ///
    /// Panics if `theta_dot.len() != theta.len()` (a programming error: both are the same
    /// flattened gain block).
    // Inlined into the adaptive law's blocks, the rate it corrects stays in registers: −400 instructions per
    // controller tick (callgrind), where the call kept it going through memory.
    #[inline(always)]
    pub fn project(&self, theta: &[f64], theta_dot: &mut [f64]) -> bool {
        assert_eq!(
            theta.len(),
            theta_dot.len(),
            "EllipsoidProjection::project: theta has {} entries but theta_dot has {}",
            theta.len(),
            theta_dot.len()
        );
        let (norm_sq, dot) = theta
            .iter()
            .zip(theta_dot.iter())
            .fold((0.0, 0.0), |(n, d), (t, td)| (n + t * t, d + t * td));
        let h = self.h_from_norm_sq(norm_sq);
        if h > 0.0 && dot > 0.0 {
            let k = h * dot / norm_sq;
            for (td, t) in theta_dot.iter_mut().zip(theta) {
                *td -= k * t;
            }
            true
        } else {
            false
        }
    }
}
