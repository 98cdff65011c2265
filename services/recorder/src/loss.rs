//! Counting samples the recorder never saw: every publisher numbers its samples from 0, so a
//! gap in one publisher's `seq` is samples overwritten before the recorder read them.

use crate::Sample;
use kennel_runtime::SeqGaps;

/// Sources tracked per topic; more (controllers during many swaps) share the last slot.
const SOURCES: usize = 40;
const TOPICS: usize = shared_types::topics::ALL.len();

/// Per topic and source, the next `seq` expected; per topic, the samples missed.
pub struct LossCounter {
    sources: [[SeqGaps; SOURCES]; TOPICS],
    missed: [u64; TOPICS],
}

impl Default for LossCounter {
    fn default() -> Self {
        Self {
            sources: [[SeqGaps::default(); SOURCES]; TOPICS],
            missed: [0; TOPICS],
        }
    }
}

impl LossCounter {
    /// Notes a received sample.
    pub fn observe(&mut self, sample: &Sample) {
        let topic = sample.topic_index();
        let source = (sample.source() as usize).min(SOURCES - 1);
        self.missed[topic] += self.sources[topic][source].observe(sample.header().seq);
    }

    /// Samples missed per topic (`shared_types::topics::ALL` order).
    pub fn missed(&self) -> [u64; TOPICS] {
        self.missed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shared_types::SensorSample;

    fn sensor(seq: u64) -> Sample {
        let mut s = SensorSample::default();
        s.header.seq = seq;
        Sample::Sensor(s)
    }

    #[test]
    fn counts_gaps_but_not_a_late_start() {
        let mut loss = LossCounter::default();
        for seq in [5, 6, 9, 10] {
            loss.observe(&sensor(seq));
        }
        assert_eq!(loss.missed()[0], 2);
    }
}
