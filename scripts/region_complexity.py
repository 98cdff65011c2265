"""Mean terrain complexity C_m per terrain region of a recorded run, one value per gait cycle
(paper A's Table 1 layout).

    kennel run GRAPH --record run.mcap      # a graph with a `terrain` node
    .venv/bin/python scripts/region_complexity.py run.mcap [--json]

Each completed gait cycle (a new `gait_cycle` on /kennel/terrain) counts once, in the region
the ground truth gives at the cycle's middle tick (halfway between the previous cycle's end
and its own), so a cycle that straddles a region border counts where most of it was walked.
The assessment before the first completed cycle (gait_cycle 0) is not a cycle and is skipped.
With --json the result is printed as JSON (the integration test tests/tests/terrain_regions.rs
reads it): {"regions": {"1": {"cycles": n, "complexity": [x, y, z]}, ...}, "final_x": m}.
"""
import collections
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def region_means(path):
    region_by_tick = {}
    final_x = None
    cycle_ends = []  # (tick, C_m) of each completed cycle
    last_cycle = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = ["/kennel/ground_truth", "/kennel/terrain"]
        for _, channel, _, m in reader.iter_decoded_messages(topics=topics):
            tick = m.header.origin_seq
            if channel.topic == "/kennel/ground_truth":
                region_by_tick[tick] = m.terrain_region
                final_x = m.base_position[0]
            elif m.gait_cycle != last_cycle:
                last_cycle = m.gait_cycle
                cycle_ends.append((tick, list(m.complexity)))

    sums = collections.defaultdict(lambda: [0.0, 0.0, 0.0, 0])
    start = 0
    for tick, c in cycle_ends:
        middle = (start + tick) // 2
        start = tick
        s = sums[region_by_tick.get(middle, 0)]
        for i in range(3):
            s[i] += c[i]
        s[3] += 1
    regions = {
        str(r): {"cycles": s[3], "complexity": [s[i] / s[3] for i in range(3)]}
        for r, s in sorted(sums.items())
    }
    return {"regions": regions, "final_x": final_x}


def main():
    args = sys.argv[1:]
    as_json = "--json" in args
    files = [a for a in args if a != "--json"]
    if len(files) != 1:
        raise SystemExit(__doc__)
    result = region_means(files[0])
    if as_json:
        print(json.dumps(result))
        return
    print("region  cycles  C_m[x]  C_m[y]  C_m[z]")
    for region, r in result["regions"].items():
        print(f"{region:>6}  {r['cycles']:>6}  " + "  ".join(f"{v:.4f}" for v in r["complexity"]))
    print(f"final x {result['final_x']:.2f} m")


if __name__ == "__main__":
    main()
