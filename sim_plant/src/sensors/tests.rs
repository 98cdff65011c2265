//! Statistical tests of the sensor models. Sample counts are chosen so every tolerance is at
//! least 6 standard errors wide, and seeds are fixed, so the tests cannot flake.

use super::*;
use crate::{N_FEET, N_JOINTS};
use nalgebra::{UnitQuaternion, Vector3};

const DT: f64 = 0.002;

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

fn sensors(cfg: &SensorsConfig) -> Sensors {
    Sensors::new(cfg, DT).expect("valid config")
}

#[test]
fn imu_white_noise_matches_the_noise_density() {
    let cfg = SensorsConfig {
        seed: 7,
        imu: ImuConfig {
            accel_bias_random_walk: 0.0,
            gyro_bias_random_walk: 0.0,
            accel_initial_bias: [0.1, -0.2, 0.3],
            gyro_initial_bias: [0.01, 0.0, -0.02],
            ..ImuConfig::default()
        },
        ..SensorsConfig::default()
    };
    let mut s = sensors(&cfg);
    let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
    let a_world = Vector3::new(1.0, 0.0, 0.5);
    let omega = Vector3::new(0.2, -0.1, 0.4);
    let f_true = q.inverse_transform_vector(&(a_world - crate::GRAVITY));
    let n = 100_000;
    let mut acc = [(); 3].map(|()| Vec::with_capacity(n));
    let mut gyr = [(); 3].map(|()| Vec::with_capacity(n));
    for _ in 0..n {
        let m = s.imu.sample(&q, &a_world, &omega);
        for i in 0..3 {
            acc[i].push(m.accel[i]);
            gyr[i].push(m.gyro[i]);
        }
    }
    let sa = cfg.imu.accel_noise_density / DT.sqrt();
    let sg = cfg.imu.gyro_noise_density / DT.sqrt();
    for i in 0..3 {
        let (m, sd) = mean_std(&acc[i]);
        let expect = f_true[i] + cfg.imu.accel_initial_bias[i];
        assert!(
            (m - expect).abs() < 6.0 * sa / (n as f64).sqrt(),
            "accel mean {i}"
        );
        assert!((sd / sa - 1.0).abs() < 0.03, "accel std {i}: {sd} vs {sa}");
        let (m, sd) = mean_std(&gyr[i]);
        let expect = omega[i] + cfg.imu.gyro_initial_bias[i];
        assert!(
            (m - expect).abs() < 6.0 * sg / (n as f64).sqrt(),
            "gyro mean {i}"
        );
        assert!((sd / sg - 1.0).abs() < 0.03, "gyro std {i}: {sd} vs {sg}");
    }
}

#[test]
fn imu_at_rest_reads_plus_g_along_base_z() {
    let cfg = SensorsConfig {
        imu: ImuConfig::ideal(),
        ..SensorsConfig::default()
    };
    let mut s = sensors(&cfg);
    let m = s.imu.sample(
        &UnitQuaternion::identity(),
        &Vector3::zeros(),
        &Vector3::zeros(),
    );
    assert_eq!(m.accel, Vector3::new(0.0, 0.0, 9.81));
    assert_eq!(m.gyro, Vector3::zeros());
}

#[test]
fn imu_bias_variance_grows_linearly_with_the_random_walk() {
    // 1000 independent IMUs (seeds), 3 axes each: 3000 bias samples per check, so the
    // sample variance has a relative standard error of 2.6 %; tolerance 15 %.
    let rw_a = 0.01;
    let rw_g = 0.001;
    let (n1, n2) = (250, 1000);
    let mut acc = [Vec::new(), Vec::new()];
    let mut gyr = [Vec::new(), Vec::new()];
    for seed in 0..1000 {
        let cfg = SensorsConfig {
            seed,
            imu: ImuConfig {
                accel_noise_density: 0.0,
                gyro_noise_density: 0.0,
                accel_bias_random_walk: rw_a,
                gyro_bias_random_walk: rw_g,
                accel_initial_bias: [0.0; 3],
                gyro_initial_bias: [0.0; 3],
            },
            ..SensorsConfig::default()
        };
        let mut s = sensors(&cfg);
        let q = UnitQuaternion::identity();
        for k in 1..=n2 {
            let m = s.imu.sample(&q, &Vector3::zeros(), &Vector3::zeros());
            if k == n1 || k == n2 {
                let j = usize::from(k == n2);
                acc[j].extend(s.imu.accel_bias().iter());
                gyr[j].extend(s.imu.gyro_bias().iter());
                // With white noise off the reading is truth plus bias.
                assert!((m.gyro - s.imu.gyro_bias()).norm() < 1e-15);
            }
        }
    }
    for (j, n) in [n1, n2].into_iter().enumerate() {
        let t = n as f64 * DT;
        let (ma, sa) = mean_std(&acc[j]);
        let (mg, sg) = mean_std(&gyr[j]);
        let (ea, eg) = (rw_a * t.sqrt(), rw_g * t.sqrt());
        assert!(ma.abs() < 6.0 * ea / 3000f64.sqrt() && mg.abs() < 6.0 * eg / 3000f64.sqrt());
        assert!(
            (sa * sa / (ea * ea) - 1.0).abs() < 0.15,
            "accel var at {t}s"
        );
        assert!((sg * sg / (eg * eg) - 1.0).abs() < 0.15, "gyro var at {t}s");
    }
}

#[test]
fn same_seed_same_noise_different_seed_different_noise() {
    let run = |seed| {
        let mut s = sensors(&SensorsConfig {
            seed,
            ..SensorsConfig::default()
        });
        let q = UnitQuaternion::identity();
        (0..10)
            .map(|_| s.imu.sample(&q, &Vector3::zeros(), &Vector3::zeros()).accel)
            .collect::<Vec<_>>()
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn encoder_positions_are_quantized_to_one_count() {
    let cfg = SensorsConfig {
        encoders: EncoderConfig {
            position_noise_std: 0.0,
            ..EncoderConfig::default()
        },
        ..SensorsConfig::default()
    };
    let step = cfg.encoders.resolution();
    assert!((step - std::f64::consts::TAU / 32768.0).abs() < 1e-18);
    let mut s = sensors(&cfg);
    for k in 0..500 {
        let q: [f64; N_JOINTS] = std::array::from_fn(|j| -2.0 + 0.0137 * (k * N_JOINTS + j) as f64);
        let m = s.encoders.sample(&q);
        for (out, truth) in m.position.iter().zip(&q) {
            let counts = out / step;
            assert!((counts - counts.round()).abs() < 1e-6);
            assert!((out - truth).abs() <= 0.5 * step + 1e-12);
        }
    }
}

#[test]
fn encoder_velocity_is_the_finite_difference_of_counts() {
    let cfg = SensorsConfig {
        encoders: EncoderConfig {
            position_noise_std: 0.0,
            ..EncoderConfig::default()
        },
        ..SensorsConfig::default()
    };
    let step = cfg.encoders.resolution();
    let mut s = sensors(&cfg);
    let speed = 0.5;
    let first = s.encoders.sample(&[0.1; N_JOINTS]);
    assert_eq!(first.velocity, [0.0; N_JOINTS]);
    let n = 1000;
    let mut sum = 0.0;
    for k in 1..=n {
        let m = s.encoders.sample(&[0.1 + speed * k as f64 * DT; N_JOINTS]);
        let counts = m.velocity[0] * DT / step;
        assert!(
            (counts - counts.round()).abs() < 1e-6,
            "velocity is whole counts per tick"
        );
        sum += m.velocity[0];
    }
    // The differences telescope: mean error at most one count over the whole run.
    assert!((sum / n as f64 - speed).abs() <= step / (n as f64 * DT) + 1e-12);

    // With a low-pass the velocity settles on the true speed.
    let mut lp = sensors(&SensorsConfig {
        encoders: EncoderConfig {
            position_noise_std: 0.0,
            velocity_cutoff_hz: Some(20.0),
            ..EncoderConfig::default()
        },
        ..SensorsConfig::default()
    });
    let mut v = 0.0;
    for k in 0..2000 {
        v = lp
            .encoders
            .sample(&[speed * k as f64 * DT; N_JOINTS])
            .velocity[3];
    }
    assert!((v - speed).abs() < 0.02, "{v}");
}

#[test]
fn encoder_noise_adds_before_quantization() {
    let sigma = 0.01;
    let cfg = SensorsConfig {
        seed: 5,
        encoders: EncoderConfig {
            position_noise_std: sigma,
            ..EncoderConfig::default()
        },
        ..SensorsConfig::default()
    };
    let step = cfg.encoders.resolution();
    let mut s = sensors(&cfg);
    let mut err = Vec::new();
    for _ in 0..10_000 {
        let m = s.encoders.sample(&[0.3; N_JOINTS]);
        err.extend(m.position.iter().map(|p| p - 0.3));
    }
    let (m, sd) = mean_std(&err);
    let expect = (sigma * sigma + step * step / 12.0).sqrt();
    assert!(m.abs() < 6.0 * expect / (err.len() as f64).sqrt());
    assert!((sd / expect - 1.0).abs() < 0.03);
}

#[test]
fn joint_torque_noise_statistics() {
    let mut s = sensors(&SensorsConfig {
        seed: 9,
        ..SensorsConfig::default()
    });
    let tau: [f64; N_JOINTS] = std::array::from_fn(|j| j as f64 - 5.0);
    let mut err = Vec::new();
    for _ in 0..10_000 {
        let m = s.joint_torque.sample(&tau);
        err.extend(m.iter().zip(&tau).map(|(a, b)| a - b));
    }
    let (m, sd) = mean_std(&err);
    assert!(m.abs() < 6.0 * 0.1 / (err.len() as f64).sqrt());
    assert!((sd / 0.1 - 1.0).abs() < 0.03);
}

#[test]
fn foot_contact_flag_thresholds_the_noisy_force() {
    let mut s = sensors(&SensorsConfig {
        seed: 2,
        ..SensorsConfig::default()
    });
    let truth = [30.0, 0.0, 61.0, 15.0];
    let mut err = Vec::new();
    let mut at_threshold = 0;
    let n = 20_000;
    for _ in 0..n {
        let m = s.foot_contact.sample(&truth);
        // 15 N = 7.5 sigma from 30 N and from 0 N: never misread with these seeds.
        assert!(m.contact[0] && !m.contact[1] && m.contact[2]);
        for (i, f) in m.force.iter().enumerate() {
            assert_eq!(m.contact[i], *f > 15.0);
        }
        at_threshold += usize::from(m.contact[3]);
        err.extend(m.force.iter().zip(&truth).map(|(a, b)| a - b));
    }
    // At exactly the threshold the flag is a coin toss: 50 % +- 6 standard errors.
    let p = at_threshold as f64 / f64::from(n);
    assert!((p - 0.5).abs() < 6.0 * 0.5 / f64::from(n).sqrt(), "{p}");
    let (m, sd) = mean_std(&err);
    assert!(m.abs() < 6.0 * 2.0 / (err.len() as f64).sqrt());
    assert!((sd / 2.0 - 1.0).abs() < 0.03);
    assert_eq!(truth.len(), N_FEET);
}

#[test]
fn gps_fixes_at_10_hz_and_drops_out_as_configured() {
    let p = Vector3::new(1.0, 2.0, 0.3);
    let count = |dropouts: Vec<Dropout>, accumulate: bool| {
        let mut s = sensors(&SensorsConfig {
            gps: GpsConfig {
                dropouts,
                ..GpsConfig::default()
            },
            ..SensorsConfig::default()
        });
        let mut valid_ticks = Vec::new();
        let mut t = 0.0;
        for k in 0..5000 {
            if !accumulate {
                t = k as f64 * DT;
            }
            let m = s.gps.sample(t, &p);
            if m.valid {
                valid_ticks.push(k);
            }
            if accumulate {
                t += DT;
            }
        }
        valid_ticks
    };
    for accumulate in [false, true] {
        let ticks = count(Vec::new(), accumulate);
        assert_eq!(ticks.len(), 100, "10 s at 10 Hz");
        assert!(
            ticks.iter().enumerate().all(|(i, k)| *k == 50 * i),
            "{ticks:?}"
        );
    }
    let ticks = count(
        vec![Dropout {
            start: 2.0,
            duration: 1.0,
        }],
        false,
    );
    assert_eq!(ticks.len(), 90);
    assert!(ticks.iter().all(|k| !(1000..1500).contains(k)));
    assert!(ticks.contains(&950) && ticks.contains(&1500));
}

#[test]
fn gps_noise_statistics_and_hold_between_fixes() {
    let mut s = sensors(&SensorsConfig {
        seed: 1,
        ..SensorsConfig::default()
    });
    let p = Vector3::new(-3.0, 4.0, 1.0);
    let n = 20_000;
    let mut err = [(); 3].map(|()| Vec::with_capacity(n));
    for k in 0..n {
        let t = k as f64 * 0.1;
        let m = s.gps.sample(t, &p);
        assert!(m.valid);
        let held = s.gps.sample(t + 0.05, &p);
        assert!(!held.valid);
        assert_eq!(held.position, m.position);
        for i in 0..3 {
            err[i].push(m.position[i] - p[i]);
        }
    }
    for (i, sigma) in [0.02, 0.02, 0.03].into_iter().enumerate() {
        let (m, sd) = mean_std(&err[i]);
        assert!(m.abs() < 6.0 * sigma / (n as f64).sqrt());
        assert!((sd / sigma - 1.0).abs() < 0.04, "axis {i}: {sd}");
    }
}

#[test]
fn sensor_config_errors_name_the_field() {
    let cfg = SensorsConfig {
        gps: GpsConfig {
            dropouts: vec![Dropout {
                start: 1.0,
                duration: f64::NAN,
            }],
            ..GpsConfig::default()
        },
        ..SensorsConfig::default()
    };
    let msg = Sensors::new(&cfg, DT).unwrap_err().to_string();
    assert!(msg.starts_with("sensors.gps.dropouts[0].duration"), "{msg}");
    let msg = Sensors::new(&SensorsConfig::default(), 0.0)
        .unwrap_err()
        .to_string();
    assert!(msg.starts_with("sample_period"), "{msg}");
    let cfg = SensorsConfig {
        imu: ImuConfig {
            gyro_initial_bias: [0.0, f64::INFINITY, 0.0],
            ..ImuConfig::default()
        },
        ..SensorsConfig::default()
    };
    let msg = Sensors::new(&cfg, DT).unwrap_err().to_string();
    assert!(msg.starts_with("sensors.imu.gyro_initial_bias[1]"), "{msg}");
}

/// A diverging simulation's angles grow past what a count can hold before they turn NaN: the
/// counts saturate and their difference must not overflow (it panicked in a debug build).
#[test]
fn encoder_counts_saturate_on_absurd_angles_without_overflow() {
    let cfg = SensorsConfig::default();
    let mut s = sensors(&cfg);
    s.encoders.sample(&[-1e300; N_JOINTS]);
    let m = s.encoders.sample(&[1e300; N_JOINTS]);
    assert!(
        m.velocity.iter().all(|v| v.is_finite() && *v > 0.0),
        "{m:?}"
    );
}
