//! The ground's force on each foot as a line in 3D, `/foot_forces` (`visualization_msgs/Marker`
//! line list): from the foot's centre along the force, 0.002 m per N (a 12 kg robot's standing
//! ~30 N per foot is 6 cm), at 100 Hz of ground truth. The same forces are on
//! `/foot_force/<leg>` as numbers for plots; this draws them where they act.

use crate::cdr::CdrWriter;
use crate::marker;
use shared_types::{GroundTruth, LEGS};

/// Line length per newton, m/N.
pub const METRES_PER_NEWTON: f64 = 0.002;
/// Every this many ground-truth samples (10 ms at the 1 kHz plant): enough for a viewer, a
/// tenth of the bytes.
pub const EVERY: u64 = 10;
const LINE_WIDTH_M: f64 = 0.01;
const GREEN: [f32; 4] = [0.1, 0.75, 0.2, 1.0];

/// The line list of sample `g` into `cdr`, if it is one of every [`EVERY`] (by its plant
/// tick); a foot without force gets no line.
pub(crate) fn write(cdr: &mut CdrWriter, g: &GroundTruth) -> bool {
    if !g.header.origin_seq.is_multiple_of(EVERY) {
        return false;
    }
    let pushing = |leg: &usize| g.foot_force[3 * leg..3 * leg + 3].iter().any(|f| *f != 0.0);
    let legs = (0..LEGS).filter(pushing);
    marker::begin(
        cdr,
        g.header.sim_time_ns,
        "foot_forces",
        marker::LINE_LIST,
        marker::ADD,
        [LINE_WIDTH_M, 0.0, 0.0],
        GREEN,
    );
    cdr.u32(2 * legs.clone().count() as u32);
    for leg in legs {
        let foot = &g.foot_position[3 * leg..3 * leg + 3];
        let force = &g.foot_force[3 * leg..3 * leg + 3];
        let end: [f64; 3] = std::array::from_fn(|k| foot[k] + METRES_PER_NEWTON * force[k]);
        cdr.f64s(foot).f64s(&end);
    }
    cdr.u32(0);
    marker::end(cdr);
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_per_loaded_foot_every_tenth_tick() {
        let mut g = GroundTruth::default();
        g.foot_position[3..6].copy_from_slice(&[0.2, -0.1, 0.02]);
        g.foot_force[3..6].copy_from_slice(&[5.0, 0.0, 50.0]);
        let mut cdr = CdrWriter::default();
        g.header.origin_seq = 7;
        assert!(!write(&mut cdr, &g));
        g.header.origin_seq = 20;
        assert!(write(&mut cdr, &g));
        // From the foot, 0.01 m forward and 0.1 m up.
        let k = METRES_PER_NEWTON;
        let line = [0.2, -0.1, 0.02, 0.2 + k * 5.0, -0.1, 0.02 + k * 50.0]
            .map(f64::to_le_bytes)
            .concat();
        assert!(cdr.bytes().windows(line.len()).any(|w| w == line));
        // One foot loaded: two points, the count before them.
        let at = cdr
            .bytes()
            .windows(line.len())
            .position(|w| w == line)
            .expect("the line");
        assert_eq!(&cdr.bytes()[at - 4..at], &2_u32.to_le_bytes());
    }
}
