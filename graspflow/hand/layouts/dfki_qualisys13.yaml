# Marker layout: which marker sits on which segment, its initial offset in that segment's frame
# (metres; x along the bone, z dorsal), and the joint whose flexion moves the skin under it.
name: dfki_qualisys13
description: 'The 13 hand markers of the DFKI Qualisys recording: 3 on the back of the hand, a tip and a middle marker
  per finger. No forearm markers: the wrist is not observable and is locked.'
# Where the "middle" markers sit is not documented. The tip-to-middle distance, nearly constant over the
# recording's fairly open hand, tells: index, middle and ring 60-65 mm (a marker on the proximal phalanx,
# the ring's near its distal end), little 38 mm (just past the PIP joint, on the middle phalanx).
root: palm
markers:
  - {name: hand_top, segment: palm, offset: [0.12, 0.0, 0.02]}
  - {name: hand_left, segment: palm, offset: [0.07, 0.02, 0.02]}
  - {name: hand_right, segment: palm, offset: [0.07, -0.012, 0.02]}
  - {name: thumb_tip, segment: thumb_distal, offset: [0.0241, 0.0, 0.004]}
  - {name: thumb_middle, segment: thumb_proximal, offset: [0.0166, 0.0, 0.009]}
  - {name: index_tip, segment: index_distal, offset: [0.0185, 0.0, 0.004]}
  - {name: index_middle, segment: index_proximal, offset: [0.0222, 0.0, 0.009]}
  - {name: middle_tip, segment: middle_distal, offset: [0.0185, 0.0, 0.004]}
  - {name: middle_middle, segment: middle_proximal, offset: [0.0241, 0.0, 0.009]}
  - {name: ring_tip, segment: ring_distal, offset: [0.0185, 0.0, 0.004]}
  - {name: ring_middle, segment: ring_proximal, offset: [0.030, 0.0, 0.009]}
  - {name: little_tip, segment: little_distal, offset: [0.0166, 0.0, 0.004]}
  - {name: little_middle, segment: little_middle, offset: [0.004, 0.0, 0.008], sta_joint: little_pip_flex}
