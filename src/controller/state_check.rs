//! The invariants a [`ControllerState`] must meet before a controller adopts it from outside (an FMU state
//! restored by a master): the ticks themselves keep them, so only a forged or foreign state can break them.
use super::{Controller, ControllerState};
use crate::error::InvalidState;

impl ControllerState {
    /// Checks this state against `controller` (its funnel bounds, projection sets and latency): every value
    /// finite, a non-negative time, η present exactly with a funnel and inside its bounds, each adaptive gain block
    /// inside its projection set, and a command history the declared latency can have left. The error names the
    /// first quantity that breaks a rule, and the rule.
    pub fn validate(&self, controller: &Controller) -> Result<(), InvalidState> {
        InvalidState::finite("time", &[self.time])?;
        if self.time < 0.0 {
            return Err(InvalidState::new(
                "time",
                format!(
                    "the controller time (s since startTime) must be >= 0, got {}",
                    self.time
                ),
            ));
        }
        match (&controller.funnel, self.eta) {
            (Some(funnel), Some(eta)) => funnel.check_eta(eta)?,
            (None, None) => {}
            (Some(_), None) => {
                return Err(InvalidState::new(
                    "eta",
                    "is missing, but the controller is a funnel controller",
                ))
            }
            (None, Some(eta)) => {
                return Err(InvalidState::new(
                    "eta",
                    format!(
                        "must be absent for controller = {}, got {eta}",
                        controller.kind.name()
                    ),
                ))
            }
        }
        controller
            .outer
            .law
            .check_gains("outer.gains", &self.outer.gains)?;
        controller
            .inner
            .law
            .check_gains("inner.gains", &self.inner.gains)?;
        let outer = &self.outer;
        let inner = &self.inner;
        let shaper = &self.yaw_shaper;
        let vectors: [(&str, Option<&[f64]>); 14] = [
            ("outer.x_ref", Some(outer.x_ref.as_slice())),
            ("outer.command_integral", Some(outer.command_integral.as_slice())),
            (
                "outer.previous_error",
                outer.previous_error.as_ref().map(|e| e.as_slice()),
            ),
            (
                "lambda_sat_eigenvector",
                self.lambda_sat_eigenvector.as_ref().map(|e| e.as_slice()),
            ),
            (
                "inner.angle_error_integral",
                Some(inner.angle_error_integral.as_slice()),
            ),
            ("inner.rate_ref", Some(inner.rate_ref.as_slice())),
            (
                "inner.rate_ref_integral",
                Some(inner.rate_ref_integral.as_slice()),
            ),
            (
                "inner.rate_error_integral",
                Some(inner.rate_error_integral.as_slice()),
            ),
            (
                "roll_ref_differentiator.x1",
                Some(std::slice::from_ref(&self.roll_ref_differentiator.x1)),
            ),
            (
                "roll_ref_differentiator.x2",
                Some(std::slice::from_ref(&self.roll_ref_differentiator.x2)),
            ),
            (
                "pitch_ref_differentiator.x1",
                Some(std::slice::from_ref(&self.pitch_ref_differentiator.x1)),
            ),
            (
                "pitch_ref_differentiator.x2",
                Some(std::slice::from_ref(&self.pitch_ref_differentiator.x2)),
            ),
            ("held_yaw", Some(std::slice::from_ref(&self.held_yaw))),
            ("yaw_shaper.offset", Some(shaper.offset.as_slice())),
        ];
        for (quantity, values) in vectors {
            InvalidState::finite(quantity, values.unwrap_or_default())?;
        }
        if let Some(previous) = &shaper.previous {
            InvalidState::finite("yaw_shaper.previous.value", &previous.value)?;
        }
        controller.predictor.check(&self.commands)
    }
}

impl Controller {
    /// Adopts a state from outside (FMU state restore) after [`ControllerState::validate`]; on error the
    /// controller keeps its state.
    pub fn restore_state(&mut self, state: ControllerState) -> Result<(), InvalidState> {
        state.validate(self)?;
        self.set_state(state);
        Ok(())
    }
}
