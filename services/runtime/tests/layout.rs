//! A process that brings another layout of a sample to a topic is refused with a clear error
//! instead of misreading bytes.

use kennel_runtime::{ClockMode, RuntimeError, TopicService, open_iceoryx_node};
use shared_types::topics::{self, Topic};

mod other_build {
    // The sensor sample as another build might define it: one field renamed. Same size,
    // different layout hash.
    use iceoryx2::prelude::ZeroCopySend;
    shared_types::wire_sample! {
        pub struct SensorSample {
            pub imu_specific_force: [f64; 3],
            pub imu_rate: [f64; 3],
            pub joint_position: [f64; 12],
            pub joint_velocity: [f64; 12],
            pub joint_torque: [f64; 12],
            pub foot_normal_force: [f64; 4],
            pub gps_position: [f64; 3],
            pub foot_contact: [u8; 4],
            pub gps_valid: u8,
            pub reserved: [u8; 3],
        }
    }
}

#[test]
fn another_layout_of_the_same_sample_is_refused() {
    use shared_types::WireLayout;
    assert_eq!(
        size_of::<other_build::SensorSample>(),
        size_of::<shared_types::SensorSample>()
    );
    assert_ne!(
        other_build::SensorSample::LAYOUT_HASH,
        shared_types::SensorSample::LAYOUT_HASH
    );

    let run_id = format!("layout{}", std::process::id());
    {
        let node = open_iceoryx_node(&run_id, "ours").expect("node");
        let _ours = TopicService::open(&node, topics::SENSOR, ClockMode::Lockstep)
            .expect("our layout opens");
        let theirs: Topic<other_build::SensorSample> = Topic::new(topics::SENSOR.name);
        let err = TopicService::open(&node, theirs, ClockMode::Lockstep)
            .err()
            .expect("must be refused");
        assert!(
            matches!(err, RuntimeError::LayoutMismatch { .. }),
            "{err:?}"
        );
        let message = err.to_string();
        assert!(
            message.contains("'sensor'")
                && message.contains("kennel::SensorSample")
                && message.contains("layout"),
            "{message}"
        );
        // The same layout still opens alongside.
        TopicService::open(&node, topics::SENSOR, ClockMode::Lockstep)
            .expect("same layout opens again");
    }
    kennel_runtime::remove_persistent_segment(&run_id);
    assert!(
        kennel_runtime::leftover_files(&run_id).is_empty(),
        "{:?}",
        kennel_runtime::leftover_files(&run_id)
    );
}
