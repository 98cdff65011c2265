//! Counting samples a subscriber never saw: each publisher numbers its samples from 0
//! (`Header::seq`), so a jump forward in one publisher's numbers is samples lost on the way.

/// The next `seq` expected from one publisher (a new one for another publisher).
#[derive(Debug, Default, Clone, Copy)]
pub struct SeqGaps {
    next: Option<u64>,
}

impl SeqGaps {
    /// Notes a received `seq`; returns how many samples before it were missed.
    ///
    /// The first sample is no gap (a subscriber that connected late starts mid-sequence), and
    /// a lower `seq` than expected is a restarted publisher numbering from 0 again.
    pub fn observe(&mut self, seq: u64) -> u64 {
        let missed = match self.next {
            Some(expected) if seq > expected => seq - expected,
            _ => 0,
        };
        self.next = Some(seq.saturating_add(1));
        missed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_jumps_but_not_a_late_start_or_a_restart() {
        let mut gaps = SeqGaps::default();
        let missed: Vec<u64> = [5, 6, 9, 10, 0, 1, 3].map(|s| gaps.observe(s)).to_vec();
        assert_eq!(missed, [0, 0, 2, 0, 0, 0, 1]);
    }
}
