//! `visualization_msgs/Marker` bodies (Humble's fields, CDR): the fixed fields before the
//! points, and the texture, mesh and text fields after the colours, which kennel's markers
//! leave empty. `terrain_mesh`, `push_arrow` and `foot_forces` fill in what lies between.

use crate::cdr::CdrWriter;
use crate::tf_tree::WORLD_FRAME;

pub const ARROW: i32 = 0;
pub const LINE_LIST: i32 = 5;
pub const TRIANGLE_LIST: i32 = 11;
pub const ADD: i32 = 0;
pub const DELETE: i32 = 2;

/// One marker of namespace `ns` in the world frame, from its header to `frame_locked`: an
/// identity pose (the points are world coordinates), `scale`, one `color` (r, g, b, a) and no
/// lifetime (it stays until replaced or deleted). The points and colours come next.
pub(crate) fn begin(
    cdr: &mut CdrWriter,
    stamp_ns: u64,
    ns: &str,
    kind: i32,
    action: i32,
    scale: [f64; 3],
    color: [f32; 4],
) {
    cdr.reset()
        .std_header(stamp_ns, WORLD_FRAME)
        .string(ns)
        .i32(0)
        .i32(kind)
        .i32(action)
        .f64s(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
        .f64s(&scale);
    for channel in color {
        cdr.f32(channel);
    }
    cdr.i32(0).u32(0).bool(false);
}

/// After the points and colours: no texture (an empty CompressedImage), no UV coordinates, no
/// text, no mesh file.
pub(crate) fn end(cdr: &mut CdrWriter) {
    cdr.string("")
        .std_header(0, "")
        .string("")
        .u32(0)
        .u32(0)
        .string("")
        .string("")
        .string("")
        .u32(0)
        .bool(false);
}
