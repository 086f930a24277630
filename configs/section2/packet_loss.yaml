# §2, the interface: packets lost and late. The §2 pressing task with 10 % of the segments
# lost (in bursts of 2 on average), 5 % of the others a cycle late, and a 60 ms outage (six
# packets in a row) at 1.5 s. The robot keeps executing the newest segment it has, whose
# knots reach 6 servo time constants (80 ms) ahead, so the command goes on without a jump;
# summary.json counts every packet, the log marks each one (/fcctl/interface/state).
extends: pressing.yaml
name: section2_packet_loss
description: Pressing with lost and late interface packets (§2).

interface:
  packets:
    loss_probability: 0.1            # long-run share of lost packets
    burst_length: 2.0                # mean run of lost packets (Gilbert model)
    late_probability: 0.05           # of the others, arrive late
    late_cycles: 2                   # by two cycles (after a newer one: dropped as stale)
    lost: [150, 151, 152, 153, 154, 155]  # an outage of 60 ms at 1.5 s (packets 150-155)
