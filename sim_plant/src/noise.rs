//! Seeded Gaussian noise shared by the sensor models and the actuator disturbance. Each draws
//! from its own ChaCha8 stream of the run's noise seed, so adding or reconfiguring one never
//! changes the noise another one sees; ChaCha8's output is fixed by its algorithm, so runs replay bit for bit.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Stream ids of the sensors (arbitrary but fixed forever: changing one changes recordings).
pub(crate) const STREAM_IMU: u64 = 1;
pub(crate) const STREAM_ENCODERS: u64 = 2;
pub(crate) const STREAM_TORQUE: u64 = 3;
pub(crate) const STREAM_FOOT_CONTACT: u64 = 4;
pub(crate) const STREAM_GPS: u64 = 5;
pub(crate) const STREAM_ACTUATOR: u64 = 6;

/// The generator of one sensor.
pub(crate) fn stream(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// One zero-mean Gaussian draw with standard deviation `sigma`. Draws even when `sigma` is 0
/// so the stream position does not depend on the configuration.
#[inline]
pub(crate) fn gauss(rng: &mut ChaCha8Rng, sigma: f64) -> f64 {
    let z: f64 = rng.sample(StandardNormal);
    sigma * z
}

/// Three independent Gaussian draws.
#[inline]
pub(crate) fn gauss3(rng: &mut ChaCha8Rng, sigma: f64) -> Vector3<f64> {
    Vector3::new(gauss(rng, sigma), gauss(rng, sigma), gauss(rng, sigma))
}
