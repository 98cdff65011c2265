"""What the controller swaps of a recorded run did to the robot's commands, as JSON.

    kennel run GRAPH --record run.mcap      # a realtime graph with [[swap]] entries
    .venv/bin/python scripts/swap_report.py run.mcap

- activations: the orchestrator's Activate events on /kennel/control (one per swap);
- switches: ticks where the applied command's source changed (its seq restarts with the new
  controller process);
- ticks_without_command: ground-truth ticks after the first commanded one that applied none;
- max_torque_step_at_switch / max_torque_step_elsewhere: largest |tau_k - tau_(k-1)| of any
  joint (N m, the plant's applied torque) at a switch tick, and at every other tick.
"""
import json
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

NONE = 2**64 - 1
ACTIVATE = 4

activations = 0
ticks = []  # (seq of the applied command, joint torques)
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, decoder_factories=[DecoderFactory()])
    for _, channel, _, m in reader.iter_decoded_messages(topics=["/kennel/control", "/kennel/ground_truth"]):
        if channel.topic == "/kennel/control":
            activations += int(m.command == ACTIVATE)
        else:
            ticks.append((m.applied_command_seq, list(m.joint_torque)))

first = next((i for i, (seq, _) in enumerate(ticks) if seq != NONE), len(ticks))
without = sum(1 for seq, _ in ticks[first:] if seq == NONE)
switches, at_switch, elsewhere = 0, 0.0, 0.0
for k in range(first + 1, len(ticks)):
    (prev_seq, prev_tau), (seq, tau) = ticks[k - 1], ticks[k]
    step = max(abs(a - b) for a, b in zip(tau, prev_tau))
    if seq != NONE and prev_seq != NONE and seq < prev_seq:
        switches += 1
        at_switch = max(at_switch, step)
    else:
        elsewhere = max(elsewhere, step)
print(json.dumps({
    "activations": activations,
    "switches": switches,
    "ticks": len(ticks) - first,
    "ticks_without_command": without,
    "max_torque_step_at_switch": at_switch,
    "max_torque_step_elsewhere": elsewhere,
}))
