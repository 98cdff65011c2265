//! Paper B's adaptive stiffness: K_v(t) = K_v(t - lambda) - gamma ∇Γ with
//! ∇Γ = Ė D^-1 - B T_e, taken per axis (diagonal K, D, B) and mapped from the gradient with
//! respect to the stiffness force K_v E to the gradient with respect to K_v by the chain rule
//! (one factor E), with the sign that stiffens while the error is being driven away and
//! relaxes while it decays (see [`AdaptiveStiffness::update`]). lambda is the control period,
//! so gamma is a rate. A leak towards K_v = 0 and a clamp keep K_v bounded and K_0 + K_v > 0.

/// Diagonal adaptive stiffness of `N` axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveStiffness<const N: usize> {
    kv: [f64; N],
    min: [f64; N],
    max: [f64; N],
    gamma: [f64; N],
    b: [f64; N],
    leak: f64,
}

/// ∇Γ_i = Ė_i / D_i - B_i T_e,i: the gradient of the paper's cost with respect to the
/// adaptive stiffness force of axis i.
pub fn gradient<const N: usize>(
    e_dot: &[f64; N],
    d: &[f64; N],
    b: &[f64; N],
    t_ext: &[f64; N],
) -> [f64; N] {
    std::array::from_fn(|i| e_dot[i] / d[i] - b[i] * t_ext[i])
}

impl<const N: usize> AdaptiveStiffness<N> {
    pub fn new(min: [f64; N], max: [f64; N], gamma: [f64; N], b: [f64; N], leak: f64) -> Self {
        Self {
            kv: [0.0; N],
            min,
            max,
            gamma,
            b,
            leak,
        }
    }

    /// Current K_v.
    pub fn kv(&self) -> [f64; N] {
        self.kv
    }

    /// One update over `dt` s with error E = desired - actual, its rate Ė, damping D and
    /// external wrench T_e (same axes): K̇_v = γ ∇Γ E - leak K_v. Both terms of the gradient
    /// raise K_v while the error grows along the disturbance (Ė E > 0, or T_e pushing the
    /// trunk away from the reference, T_e E < 0) and lower it while the error decays. The Ė
    /// term alone is γ/(2D) d(E²): unclamped and without the leak it makes K_v a function of
    /// E (a hardening spring; the opposite sign, a softening one), which stores energy and
    /// gives it back. Only the clamp and the leak make it lose some, and only the T_e term
    /// gives K_v a memory of the disturbance; see docs/papers.md. Non-finite inputs leave K_v
    /// unchanged.
    pub fn update(
        &mut self,
        e: &[f64; N],
        e_dot: &[f64; N],
        d: &[f64; N],
        t_ext: &[f64; N],
        dt: f64,
    ) {
        let grad = gradient(e_dot, d, &self.b, t_ext);
        for i in 0..N {
            let step = dt * (self.gamma[i] * grad[i] * e[i] - self.leak * self.kv[i]);
            if step.is_finite() {
                self.kv[i] = (self.kv[i] + step).clamp(self.min[i], self.max[i]);
            }
        }
    }

    /// Leak only (no error information this tick, e.g. a leg in stance).
    pub fn relax(&mut self, dt: f64) {
        for i in 0..N {
            self.kv[i] =
                (self.kv[i] * (1.0 - self.leak * dt).max(0.0)).clamp(self.min[i], self.max[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain() -> AdaptiveStiffness<1> {
        AdaptiveStiffness::new([-100.0], [500.0], [1.0e4], [0.01], 0.0)
    }

    #[test]
    fn stiffens_while_a_disturbance_drives_the_error_and_softens_while_it_decays() {
        // Pushed towards +y: E = y_d - y < 0 and growing, T_e > 0; each term alone stiffens.
        let mut k = gain();
        k.update(&[-0.02], &[-0.3], &[100.0], &[80.0], 0.01);
        assert!(k.kv()[0] > 0.0, "{:?}", k.kv());
        let mut k = gain();
        k.update(&[-0.02], &[0.0], &[100.0], &[80.0], 0.01);
        assert!(k.kv()[0] > 0.0, "{:?}", k.kv());
        // Recovering: E < 0 shrinking (Ė > 0), no external force.
        let mut k = gain();
        k.update(&[-0.02], &[0.3], &[100.0], &[0.0], 0.01);
        assert!(k.kv()[0] < 0.0, "{:?}", k.kv());
        // Mirror image gives the same stiffness change (a stiffness has no sign of motion).
        let mut m = gain();
        m.update(&[0.02], &[-0.3], &[100.0], &[0.0], 0.01);
        assert_eq!(m.kv(), k.kv());
    }

    #[test]
    fn stays_within_bounds_and_leaks_back() {
        let mut k = AdaptiveStiffness::new([-100.0], [500.0], [1.0e9], [0.0], 2.0);
        for _ in 0..100 {
            k.update(&[-0.1], &[-1.0], &[10.0], &[0.0], 0.002);
        }
        assert_eq!(k.kv(), [500.0]);
        k.update(&[f64::NAN], &[-1.0], &[10.0], &[0.0], 0.002);
        assert_eq!(k.kv(), [500.0]);
        // 6 s at 2 1/s: 500 e^-12 = 3e-3.
        for _ in 0..3000 {
            k.relax(0.002);
        }
        assert!(k.kv()[0].abs() < 0.1, "{:?}", k.kv());
    }
}
