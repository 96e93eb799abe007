# Marker layout: which marker sits on which segment, its initial offset in that segment's frame
# (metres; x along the bone, z dorsal), and the joint whose flexion moves the skin under it.
name: lab27
description: The virtual lab's 27 dorsal markers (docs/lab.md); offsets for an 18.5 cm hand, refined by calibration.
root: forearm
markers:
  - {name: forearm_radial, segment: forearm, offset: [-0.015, 0.028, 0.004], sta_joint: wrist_flex}
  - {name: forearm_ulnar, segment: forearm, offset: [-0.015, -0.028, 0.006], sta_joint: wrist_flex}
  - {name: forearm_dorsal, segment: forearm, offset: [-0.08, 0.0, 0.026]}
  - {name: palm_index_base, segment: palm, offset: [0.0259, 0.0139, 0.016]}
  - {name: palm_middle_shaft, segment: palm, offset: [0.0555, 0.0, 0.017]}
  - {name: index_knuckle, segment: palm, offset: [0.0851, 0.0185, 0.012], sta_joint: index_mcp_flex}
  - {name: middle_knuckle, segment: palm, offset: [0.0906, 0.0, 0.012], sta_joint: middle_mcp_flex}
  - {name: ring_metacarpal, segment: ring_metacarpal, offset: [0.0361, -0.0028, 0.014]}
  - {name: ring_knuckle, segment: ring_metacarpal, offset: [0.0722, -0.0055, 0.012], sta_joint: ring_mcp_flex}
  - {name: little_metacarpal, segment: little_metacarpal, offset: [0.0328, -0.0051, 0.014]}
  - {name: little_knuckle, segment: little_metacarpal, offset: [0.0657, -0.0102, 0.012], sta_joint: little_mcp_flex}
  - {name: index_proximal, segment: index_proximal, offset: [0.0222, 0.0, 0.009]}
  - {name: index_middle, segment: index_middle, offset: [0.013, 0.0, 0.008], sta_joint: index_pip_flex}
  - {name: index_nail, segment: index_distal, offset: [0.0111, 0.0, 0.007]}
  - {name: middle_proximal, segment: middle_proximal, offset: [0.0241, 0.0, 0.009]}
  - {name: middle_middle, segment: middle_middle, offset: [0.0148, 0.0, 0.008], sta_joint: middle_pip_flex}
  - {name: middle_nail, segment: middle_distal, offset: [0.0111, 0.0, 0.007]}
  - {name: ring_proximal, segment: ring_proximal, offset: [0.0222, 0.0, 0.009]}
  - {name: ring_middle, segment: ring_middle, offset: [0.0139, 0.0, 0.008], sta_joint: ring_pip_flex}
  - {name: ring_nail, segment: ring_distal, offset: [0.0111, 0.0, 0.007]}
  - {name: little_proximal, segment: little_proximal, offset: [0.0176, 0.0, 0.009]}
  - {name: little_middle, segment: little_middle, offset: [0.0102, 0.0, 0.008], sta_joint: little_pip_flex}
  - {name: little_nail, segment: little_distal, offset: [0.01, 0.0, 0.007]}
  - {name: thumb_metacarpal_side, segment: thumb_metacarpal, offset: [0.02, 0.011, 0.004]}
  - {name: thumb_metacarpal, segment: thumb_metacarpal, offset: [0.0244, 0.0, 0.012]}
  - {name: thumb_proximal, segment: thumb_proximal, offset: [0.0166, 0.0, 0.009], sta_joint: thumb_mcp_flex}
  - {name: thumb_nail, segment: thumb_distal, offset: [0.0144, 0.0, 0.007]}
