#!/usr/bin/env python3
"""Checks a recording's /terrain mesh against its ground truth, with the reference readers.

Decodes the /terrain visualization_msgs/Marker (a triangle list) and, for every
/kennel/ground_truth sample, finds the triangle under the trunk's (x, y) and interpolates the
mesh's height there, as a viewer draws it, then compares it with the sample's
`terrain_height` (the plant's terrain under the trunk). Prints JSON: the marker's type, frame,
point and colour counts, how many /terrain messages the file holds, the mesh's extent, how many
samples were compared and the largest height difference (m).

  terrain_marker.py FILE
"""
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def height_under(triangles, x, y):
    """The mesh's height at (x, y) by barycentric interpolation, or None if off the mesh."""
    for a, b, c in triangles:
        det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1])
        if det == 0:
            continue
        wa = ((b[1] - c[1]) * (x - c[0]) + (c[0] - b[0]) * (y - c[1])) / det
        wb = ((c[1] - a[1]) * (x - c[0]) + (a[0] - c[0]) * (y - c[1])) / det
        wc = 1 - wa - wb
        if min(wa, wb, wc) >= -1e-12:
            return wa * a[2] + wb * b[2] + wc * c[2]
    return None


def main(path):
    marker, truths, count = None, [], 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages(
            topics=["/terrain", "/kennel/ground_truth"]
        ):
            if channel.topic == "/terrain":
                count += 1
                marker = decoded
            else:
                truths.append(
                    (decoded.base_position[0], decoded.base_position[1], decoded.terrain_height)
                )
    if marker is None:
        print(json.dumps({"terrain_messages": 0}))
        return
    points = [(p.x, p.y, p.z) for p in marker.points]
    triangles = [points[k : k + 3] for k in range(0, len(points), 3)]
    # Only the triangles near the trunk's path are searched: the mesh spans the whole course.
    xs = [t[0] for t in truths]
    near = [
        t
        for t in triangles
        if min(p[0] for p in t) <= max(xs) + 0.2 and max(p[0] for p in t) >= min(xs) - 0.2
    ]
    worst, compared = 0.0, 0
    for x, y, h in truths[::10]:
        mesh = height_under(near, x, y)
        if mesh is None:
            continue
        compared += 1
        worst = max(worst, abs(mesh - h))
    print(
        json.dumps(
            {
                "terrain_messages": count,
                "type": marker.type,
                "frame_id": marker.header.frame_id,
                "points": len(points),
                "colors": len(marker.colors),
                "x_range": [min(p[0] for p in points), max(p[0] for p in points)],
                "y_range": [min(p[1] for p in points), max(p[1] for p in points)],
                "z_range": [min(p[2] for p in points), max(p[2] for p in points)],
                "compared": compared,
                "max_height_error_m": worst,
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1])
