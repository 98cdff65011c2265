//! One sample for a step that spans several of the plant's readings (an estimator slower than
//! the plant): the rates averaged, so the readings between steps are integrated instead of
//! skipped, the newest GPS fix kept, the rest the newest reading's. The IMU's readings are
//! each a tick's mean, so their mean is the step's (what they saw of the trunk's vibration
//! would otherwise alias into the attitude and the biases). The joint velocities are each a
//! position difference over a tick, so their mean is the difference over the step, with a
//! fraction of one reading's noise (one reading of several would carry all of it, which the
//! leg updates' noise, set for consecutive readings, does not allow for).

use nalgebra::{UnitQuaternion, Vector3};
use shared_types::SensorSample;

use crate::filter::sample_is_finite;

/// Merges `samples` (oldest first) into the newest, with the mean IMU fields and joint
/// velocities and the newest GPS fix of them all; `None` when there are none. A reading with
/// a non-finite field ([`sample_is_finite`]: most likely a corrupt packet) takes no part; one
/// reading is returned as it is.
pub fn merge(samples: &[SensorSample]) -> Option<SensorSample> {
    if let [one] = samples {
        return Some(*one);
    }
    let newest_at = samples.iter().rposition(sample_is_finite)?;
    // The readings up to the newest good one: a corrupt one after it is dropped whole.
    let samples = &samples[..=newest_at];
    let newest = &samples[newest_at];
    let mut sample = *newest;
    if let Some(mean) = mean_specific_force(samples) {
        sample.imu_specific_force = mean;
    }
    if let Some(mean) = mean_of_good(samples, |s| s.imu_angular_rate) {
        sample.imu_angular_rate = mean;
    }
    if let Some(mean) = mean_of_good(samples, |s| s.joint_velocity) {
        sample.joint_velocity = mean;
    }
    // A fix falls on one tick: a step that skipped it would lose it. It is applied at this
    // step, a few ticks late (a millimetre at walking speed, against centimetres of noise).
    if newest.gps_valid != 1
        && let Some(fix) = samples
            .iter()
            .rev()
            .find(|s| s.gps_valid == 1 && sample_is_finite(s))
    {
        sample.gps_position = fix.gps_position;
        sample.gps_valid = 1;
    }
    Some(sample)
}

/// The mean specific force of the good readings, each turned into the newest reading's base
/// frame first. A reading is the tick's mean acceleration seen in that
/// tick's base frame (sim_plant's IMU), and the filter turns the step's reading into the world
/// with the step's end attitude: an older reading taken as it is would be off by the turn
/// since, gravity with it.
fn mean_specific_force(samples: &[SensorSample]) -> Option<[f64; 3]> {
    let (mut sum, mut count) = (Vector3::zeros(), 0_u32);
    // Newer to older: `turn` takes a reading's base frame into the newest's (R_end^T R_i).
    let mut turn = UnitQuaternion::identity();
    let mut newer: Option<&SensorSample> = None;
    for s in samples.iter().rev() {
        if let Some(n) = newer {
            let tick_s = n.header.sim_time_ns.saturating_sub(s.header.sim_time_ns) as f64 * 1e-9;
            // The newer reading's rate turned the frame over its own tick.
            let rate = Vector3::from(n.imu_angular_rate);
            if rate.iter().all(|v| v.is_finite()) {
                turn *= UnitQuaternion::from_scaled_axis(rate * tick_s).inverse();
            }
        }
        newer = Some(s);
        if sample_is_finite(s) {
            sum += turn * Vector3::from(s.imu_specific_force);
            count += 1;
        }
    }
    (count > 0).then(|| (sum / f64::from(count)).into())
}

/// The mean of `field` over the good samples (`None` where there are none).
fn mean_of_good<const N: usize>(
    samples: &[SensorSample],
    field: impl Fn(&SensorSample) -> [f64; N],
) -> Option<[f64; N]> {
    let (mut sum, mut count) = ([0.0; N], 0_u32);
    for values in samples.iter().filter(|s| sample_is_finite(s)).map(field) {
        for (s, v) in sum.iter_mut().zip(values) {
            *s += v;
        }
        count += 1;
    }
    (count > 0).then(|| sum.map(|s| s / f64::from(count)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reading(force: f64, rate: f64) -> SensorSample {
        SensorSample {
            imu_specific_force: [force, 0.0, 9.81],
            imu_angular_rate: [rate, 0.0, 0.0],
            ..SensorSample::default()
        }
    }

    #[test]
    fn the_rates_are_the_readings_mean_and_the_rest_the_newest() {
        let mut samples = [reading(1.0, 0.1), reading(2.0, 0.2), reading(6.0, 0.6)];
        samples[2].joint_position[4] = 0.7;
        samples[0].joint_position[4] = 0.1;
        samples[0].joint_velocity[4] = 3.0;
        samples[1].joint_velocity[4] = -1.5;
        samples[2].joint_velocity[4] = 1.5;
        let m = merge(&samples).expect("merged");
        assert!((m.imu_specific_force[0] - 3.0).abs() < 1e-12);
        assert!((m.imu_angular_rate[0] - 0.3).abs() < 1e-12);
        assert!((m.joint_velocity[4] - 1.0).abs() < 1e-12);
        assert_eq!(m.joint_position[4], 0.7);
    }

    #[test]
    fn an_older_reading_is_turned_into_the_newest_frame() {
        // Gravity held still in the world while the trunk rolls 0.1 rad over the second
        // reading's 10 ms tick: both readings, in the newest frame, are the newest's.
        let roll = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.0, 0.0));
        let up = Vector3::new(0.0, 0.0, 9.81);
        let mut samples = [reading(0.0, 0.0), reading(0.0, 10.0)];
        samples[0].imu_specific_force = up.into();
        samples[1].imu_specific_force = roll.inverse_transform_vector(&up).into();
        samples[1].header.sim_time_ns = 10_000_000;
        let m = merge(&samples).expect("merged");
        for k in 0..3 {
            assert!(
                (m.imu_specific_force[k] - samples[1].imu_specific_force[k]).abs() < 1e-12,
                "{:?}",
                m.imu_specific_force
            );
        }
    }

    #[test]
    fn a_fix_on_a_skipped_reading_is_kept() {
        let mut samples = [reading(0.0, 0.0), reading(0.0, 0.0), reading(0.0, 0.0)];
        samples[0].gps_valid = 1;
        samples[0].gps_position = [1.0, 2.0, 3.0];
        samples[1].gps_valid = 1;
        samples[1].gps_position = [4.0, 5.0, 6.0];
        let m = merge(&samples).expect("merged");
        assert_eq!(m.gps_valid, 1);
        assert_eq!(m.gps_position, [4.0, 5.0, 6.0]);
    }

    #[test]
    fn a_reading_with_a_non_finite_imu_field_stays_out_of_the_mean() {
        let samples = [reading(f64::NAN, 0.1), reading(2.0, 0.3)];
        let m = merge(&samples).expect("merged");
        assert_eq!(m.imu_specific_force[0], 2.0);
        assert!(merge(&[]).is_none());
    }
}
