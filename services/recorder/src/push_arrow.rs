//! The push on the trunk as a `visualization_msgs/Marker` arrow on `/push`: while the plant
//! pushes, one arrow per ground-truth sample ending at the trunk's origin and pointing along
//! the force, as long as the force (0.005 m per N: 0.5 m for paper B's 100 N); once it stops,
//! one delete. A viewer shows when, where and which way the robot was pushed.

use crate::cdr::CdrWriter;
use crate::marker;
use shared_types::GroundTruth;

/// Arrow length per newton of push, m/N.
pub const METRES_PER_NEWTON: f64 = 0.005;
/// Shaft and head diameter and head length, m.
const SCALE: [f64; 3] = [0.02, 0.05, 0.08];
const RED: [f32; 4] = [0.9, 0.15, 0.1, 1.0];
const NAMESPACE: &str = "push";

/// Whether a push was drawn at the last sample, so its end is drawn once.
#[derive(Default)]
pub(crate) struct PushArrow {
    shown: bool,
}

impl PushArrow {
    /// The marker of ground-truth sample `g` into `cdr`, if there is one to write: an arrow
    /// while a force acts, a delete at the first sample without one.
    pub(crate) fn write(&mut self, cdr: &mut CdrWriter, g: &GroundTruth) -> bool {
        let stamp = g.header.sim_time_ns;
        let force = g.push_force;
        if force.iter().all(|f| *f == 0.0) {
            if !self.shown {
                return false;
            }
            self.shown = false;
            marker::begin(
                cdr,
                stamp,
                NAMESPACE,
                marker::ARROW,
                marker::DELETE,
                SCALE,
                RED,
            );
            cdr.u32(0).u32(0);
            marker::end(cdr);
            return true;
        }
        self.shown = true;
        let tip = g.base_position;
        let tail: [f64; 3] = std::array::from_fn(|k| tip[k] - METRES_PER_NEWTON * force[k]);
        marker::begin(
            cdr,
            stamp,
            NAMESPACE,
            marker::ARROW,
            marker::ADD,
            SCALE,
            RED,
        );
        cdr.u32(2).f64s(&tail).f64s(&tip);
        cdr.u32(0);
        marker::end(cdr);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_ms: u64, push_force: [f64; 3]) -> GroundTruth {
        let mut g = GroundTruth {
            base_position: [1.0, 2.0, 0.3],
            push_force,
            ..GroundTruth::default()
        };
        g.header.sim_time_ns = t_ms * 1_000_000;
        g
    }

    #[test]
    fn an_arrow_while_pushed_and_one_delete_after() {
        let mut arrow = PushArrow::default();
        let mut cdr = CdrWriter::default();
        assert!(!arrow.write(&mut cdr, &sample(1, [0.0; 3])));
        assert!(arrow.write(&mut cdr, &sample(2, [0.0, 100.0, 0.0])));
        let pushed = cdr.bytes().to_vec();
        // The tail 0.5 m against the force, the tip at the trunk: both in the message.
        let tail = [1.0_f64, 1.5, 0.3].map(f64::to_le_bytes).concat();
        let tip = [1.0_f64, 2.0, 0.3].map(f64::to_le_bytes).concat();
        let points = [tail, tip].concat();
        assert!(pushed.windows(points.len()).any(|w| w == points));
        assert!(arrow.write(&mut cdr, &sample(3, [0.0; 3])));
        assert!(cdr.bytes().len() < pushed.len(), "a delete has no points");
        assert!(!arrow.write(&mut cdr, &sample(4, [0.0; 3])));
    }
}
