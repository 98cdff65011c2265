"""What the controller swaps of a recorded run did to the robot's commands, as JSON.

    kennel run GRAPH --record run.mcap      # a realtime graph with [[swap]] entries
    .venv/bin/python scripts/swap_report.py run.mcap

- activations: the orchestrator's Activate events on /kennel/control (one per swap);
- switches: ticks where the applied command's source changed (its seq restarts with the new
  controller process), also across ticks without a command;
- ticks_without_command: ground-truth ticks after the first commanded one that applied none
  (in realtime a loaded machine makes a command miss its deadline now and then);
- ticks_without_command_at_switches: of those, the ones within 20 ticks of a switch;
- ticks_near_switches: how many ticks are within 20 ticks of a switch;
- switches_with_ticks_without_command: how many switches have such a tick within 20 ticks (a
  burst of misses from one scheduling hiccup counts once);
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

WINDOW = 20
first = next((i for i, (seq, _) in enumerate(ticks) if seq != NONE), len(ticks))
without = sum(1 for seq, _ in ticks[first:] if seq == NONE)
switch_ticks = []
last_seq = None
for k in range(first, len(ticks)):
    seq = ticks[k][0]
    if seq == NONE:
        continue
    if last_seq is not None and seq < last_seq:
        switch_ticks.append(k)
    last_seq = seq
near = set()
for k in switch_ticks:
    near.update(range(max(first, k - WINDOW), min(len(ticks), k + WINDOW + 1)))
without_at_switches = sum(1 for k in near if ticks[k][0] == NONE)
switches_with_misses = sum(
    1
    for k in switch_ticks
    if any(ticks[j][0] == NONE for j in range(max(first, k - WINDOW), min(len(ticks), k + WINDOW + 1)))
)
at_switch, elsewhere = 0.0, 0.0
switch_set = set(switch_ticks)
for k in range(first + 1, len(ticks)):
    (prev_seq, prev_tau), (seq, tau) = ticks[k - 1], ticks[k]
    step = max(abs(a - b) for a, b in zip(tau, prev_tau))
    if k in switch_set:
        # A switch right after a tick without a command steps from the plant's safe-mode
        # damping, not from the old controller: that step is not the swap's.
        if prev_seq != NONE:
            at_switch = max(at_switch, step)
    else:
        elsewhere = max(elsewhere, step)
switches = len(switch_ticks)
print(json.dumps({
    "activations": activations,
    "switches": switches,
    "ticks": len(ticks) - first,
    "ticks_without_command": without,
    "ticks_without_command_at_switches": without_at_switches,
    "ticks_near_switches": len(near),
    "switches_with_ticks_without_command": switches_with_misses,
    "max_torque_step_at_switch": at_switch,
    "max_torque_step_elsewhere": elsewhere,
}))
