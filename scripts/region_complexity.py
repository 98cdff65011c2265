"""Mean terrain complexity C_m per terrain region of a recorded run, one value per gait cycle
(paper A's Table 1 layout). The region comes from the ground truth of the same tick.

    kennel run GRAPH --record run.mcap      # a graph with a `terrain` node
    .venv/bin/python scripts/region_complexity.py run.mcap
"""
import collections
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

region_by_tick = {}
assessments = []
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for _, channel, _, m in reader.iter_decoded_messages(topics=["/kennel/ground_truth", "/kennel/terrain"]):
        if channel.topic == "/kennel/ground_truth":
            region_by_tick[m.header.origin_seq] = m.terrain_region
        else:
            assessments.append((m.header.origin_seq, list(m.complexity), m.gait_cycle))

sums = collections.defaultdict(lambda: [0.0, 0.0, 0.0, 0])
last_cycle = None
for tick, c, cycle in assessments:
    if cycle == last_cycle:
        continue
    last_cycle = cycle
    s = sums[region_by_tick.get(tick, 0)]
    for i in range(3):
        s[i] += c[i]
    s[3] += 1
print("region  cycles  C_m[x]  C_m[y]  C_m[z]")
for region in sorted(sums):
    s = sums[region]
    print(f"{region:>6}  {s[3]:>6}  " + "  ".join(f"{s[i] / s[3]:.4f}" for i in range(3)))
