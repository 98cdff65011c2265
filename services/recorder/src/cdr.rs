//! A tiny CDR (XCDR1, little endian) writer for the standard messages, which contain strings
//! and sequences and so cannot be memcpy'd. It reuses one buffer: `reset` keeps the capacity.

/// The RTPS encapsulation header for CDR_LE: every CDR message body starts with it.
pub(crate) const ENCAPSULATION_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

#[derive(Default)]
pub(crate) struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    /// Starts a new message (keeps the allocation).
    pub(crate) fn reset(&mut self) -> &mut Self {
        self.buf.clear();
        self.buf.extend_from_slice(&ENCAPSULATION_LE);
        self
    }

    pub(crate) fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Primitives are aligned to their size, counted from the end of the encapsulation header.
    fn align(&mut self, size: usize) {
        let offset = self.buf.len() - ENCAPSULATION_LE.len();
        let pad = (size - offset % size) % size;
        self.buf.extend(std::iter::repeat_n(0, pad));
    }

    pub(crate) fn u32(&mut self, value: u32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&value.to_le_bytes());
        self
    }

    pub(crate) fn i32(&mut self, value: i32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&value.to_le_bytes());
        self
    }

    pub(crate) fn f32(&mut self, value: f32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&value.to_le_bytes());
        self
    }

    /// A `bool` (one byte, no alignment).
    pub(crate) fn bool(&mut self, value: bool) -> &mut Self {
        self.buf.push(u8::from(value));
        self
    }

    pub(crate) fn f64(&mut self, value: f64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&value.to_le_bytes());
        self
    }

    /// A fixed-size `float64[N]` (no length prefix) or the fields of a nested vector.
    pub(crate) fn f64s(&mut self, values: &[f64]) -> &mut Self {
        for &v in values {
            self.f64(v);
        }
        self
    }

    /// A `float64[]` sequence: length prefix, then the elements.
    pub(crate) fn f64_seq(&mut self, values: &[f64]) -> &mut Self {
        self.u32(values.len() as u32);
        self.f64s(values)
    }

    /// A string: length including the terminating NUL, the bytes, the NUL.
    pub(crate) fn string(&mut self, value: &str) -> &mut Self {
        self.u32(value.len() as u32 + 1);
        self.buf.extend_from_slice(value.as_bytes());
        self.buf.push(0);
        self
    }

    /// A `string[]` sequence.
    pub(crate) fn string_seq(&mut self, values: &[&str]) -> &mut Self {
        self.u32(values.len() as u32);
        for v in values {
            self.string(v);
        }
        self
    }

    /// A `builtin_interfaces/Time` + `frame_id`: the `std_msgs/Header` of a message.
    pub(crate) fn std_header(&mut self, stamp_ns: u64, frame_id: &str) -> &mut Self {
        self.i32((stamp_ns / 1_000_000_000) as i32);
        self.u32((stamp_ns % 1_000_000_000) as u32);
        self.string(frame_id)
    }

    /// A header, a child frame and a pose (position, rotation `x, y, z, w`): how both
    /// `geometry_msgs/TransformStamped` and `nav_msgs/Odometry` begin.
    pub(crate) fn framed_pose(
        &mut self,
        stamp_ns: u64,
        frame_id: &str,
        child_frame_id: &str,
        position: &[f64; 3],
        rotation_xyzw: &[f64; 4],
    ) -> &mut Self {
        self.std_header(stamp_ns, frame_id)
            .string(child_frame_id)
            .f64s(position)
            .f64s(rotation_xyzw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligns_from_after_the_encapsulation_header() {
        let mut w = CdrWriter::default();
        w.reset().string("ab").f64(1.0);
        // header(4) + len(4) + "ab\0"(3) -> offset 7 after header; f64 pads to 8.
        assert_eq!(w.bytes().len(), 4 + 4 + 3 + 1 + 8);
        assert_eq!(&w.bytes()[4..8], &3u32.to_le_bytes());
        assert_eq!(&w.bytes()[12..20], &1.0f64.to_le_bytes());
    }

    #[test]
    fn reset_keeps_the_allocation() {
        let mut w = CdrWriter::default();
        w.reset().f64s(&[0.0; 64]);
        let capacity = w.buf.capacity();
        w.reset().f64s(&[0.0; 64]);
        assert_eq!(w.buf.capacity(), capacity);
    }
}
