//! External wrench T_com,e for the stiffness gradient: a momentum observer (no acceleration
//! needed), r = K_o (h(t) - h(0) - ∫ (W_applied + r) dt), a first-order low-pass of the wrench
//! the commanded forces of the feet in contact and gravity do not explain. World frame, about
//! the COM.
//! Its slow part (time constant `bias_time`) is the controller's own steady model error
//! while walking (the plant's passive joint damping and friction brake every stance leg:
//! about -20 N forward and 6 N m of pitch at 0.4 m/s); [`WrenchObserver::disturbance`] is
//! the rest, the transient external wrench the stiffness adaptation reacts to.

use nalgebra::Vector6;

#[derive(Debug, Clone, Copy)]
pub struct WrenchObserver {
    gain: f64,
    bias_time: f64,
    bias: Vector6<f64>,
    start: Option<Vector6<f64>>,
    integral: Vector6<f64>,
    estimate: Vector6<f64>,
}

impl WrenchObserver {
    pub fn new(gain: f64, bias_time: f64) -> Self {
        Self {
            gain,
            bias_time,
            bias: Vector6::zeros(),
            start: None,
            integral: Vector6::zeros(),
            estimate: Vector6::zeros(),
        }
    }

    /// Current estimate.
    pub fn estimate(&self) -> Vector6<f64> {
        self.estimate
    }

    /// The estimate without its slow part.
    pub fn disturbance(&self) -> Vector6<f64> {
        self.estimate - self.bias
    }

    /// Back to its start: the next [`WrenchObserver::update`] takes the momentum it is given
    /// as its origin.
    pub fn restart(&mut self) {
        *self = Self::new(self.gain, self.bias_time);
    }

    /// One step: `momentum` = [m v_com; I ω] now, `applied` = the wrench that acted over the
    /// last `dt` s (foot forces and gravity). A non-finite input restarts the observer.
    pub fn update(&mut self, momentum: &Vector6<f64>, applied: &Vector6<f64>, dt: f64) {
        if !(momentum.iter().chain(applied.iter()).all(|v| v.is_finite()) && dt.is_finite()) {
            self.restart();
            return;
        }
        let Some(start) = self.start else {
            self.start = Some(*momentum);
            return;
        };
        self.integral += (applied + self.estimate) * dt;
        self.estimate = (momentum - start - self.integral) * self.gain;
        let blend = (dt / self.bias_time.max(dt)).min(1.0);
        self.bias += (self.estimate - self.bias) * blend;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_a_constant_unmodelled_force() {
        // A 16 kg body with an unmodelled 100 N along y: momentum grows at 100 N.
        let mut obs = WrenchObserver::new(20.0, 2.0);
        let dt = 0.002;
        let push = Vector6::new(0.0, 100.0, 0.0, 0.0, 0.0, 0.0);
        let mut h = Vector6::zeros();
        for _ in 0..500 {
            obs.update(&h, &Vector6::zeros(), dt);
            h += push * dt;
        }
        assert!(
            (obs.estimate()[1] - 100.0).abs() < 1.0,
            "{}",
            obs.estimate()
        );
        assert!(obs.estimate()[0].abs() < 1e-9);
        // Over 1 s the slow part has taken up 1 - e^-0.5 ~ 40 % of it (less the rise time).
        let d = obs.disturbance()[1];
        assert!(d > 55.0 && d < 70.0, "{d}");
    }

    #[test]
    fn the_applied_wrench_is_no_disturbance_and_a_missing_one_is() {
        let dt = 0.002;
        let force = Vector6::new(0.0, 0.0, 60.0, 0.0, 4.0, 0.0);
        // The feet's net wrench drives the momentum exactly: nothing external.
        let mut driven = WrenchObserver::new(20.0, 2.0);
        // The feet are told to push, but the momentum does not change: the world pushed back.
        let mut held = WrenchObserver::new(20.0, 2.0);
        let mut h = Vector6::zeros();
        for _ in 0..500 {
            driven.update(&h, &force, dt);
            held.update(&Vector6::zeros(), &force, dt);
            h += force * dt;
        }
        assert!(driven.estimate().norm() < 1e-6, "{}", driven.estimate());
        assert!(
            (held.estimate() + force).norm() < 0.5,
            "{}",
            held.estimate()
        );
    }
}
