name: rbo3
title: RBO Hand 3 (right), an approximation with spring-hinge soft digits, built by graspflow
source: >-
  graspflow.robot.builders.rbo3, an approximation: Puhlmann, Harris and Brock 2022 for the design (one
  pressure input bends a whole PneuFlex finger), the contactpose paper's section IV-C for the zero posture and the
  normalisation to 90 degrees; sizes are graspflow's nominal human hand
model: {builder: rbo3}
palm: {body: palm, distal: [1, 0, 0], dorsal: [0, 0, 1]}
digits:
  thumb: {tip_body: thumb_s3, base_joint: thumb_s1}
  index: {tip_body: index_s4, base_joint: index_s1}
  middle: {tip_body: middle_s4, base_joint: middle_s1}
  ring: {tip_body: ring_s4, base_joint: ring_s1}
  little: {tip_body: little_s4, base_joint: little_s1}
# In free motion one pressure bends every segment of a digit alike.
couplings:
  index_s2: {index_s1: 1.0}
  index_s3: {index_s1: 1.0}
  index_s4: {index_s1: 1.0}
  middle_s2: {middle_s1: 1.0}
  middle_s3: {middle_s1: 1.0}
  middle_s4: {middle_s1: 1.0}
  ring_s2: {ring_s1: 1.0}
  ring_s3: {ring_s1: 1.0}
  ring_s4: {ring_s1: 1.0}
  little_s2: {little_s1: 1.0}
  little_s3: {little_s1: 1.0}
  little_s4: {little_s1: 1.0}
  thumb_s2: {thumb_s1: 1.0}
  thumb_s3: {thumb_s1: 1.0}
# Kinematic enveloping inflates the four fingers and the thumb's flexion; the thumb's opposition is the
# preshape's.
envelope: {index: 1, middle: 1, ring: 1, little: 1, thumb: 1}
# The contactpose paper's normalisation: a digit's input is its mean flexion over 90 degrees, so a segment bends a
# quarter of the human digit's summed flexion (input 1 = 4 x 67.5 = 3 x 90 degrees).
joint_map:
  human:
    thumb_opposition: {thumb_cmc_abd: 1.0}
    thumb_s1: {thumb_cmc_flex: 0.25, thumb_mcp_flex: 0.25, thumb_ip_flex: 0.25}
    index_s1: {index_mcp_flex: 0.25, index_pip_flex: 0.25, index_dip_flex: 0.25}
    middle_s1: {middle_mcp_flex: 0.25, middle_pip_flex: 0.25, middle_dip_flex: 0.25}
    ring_s1: {ring_mcp_flex: 0.25, ring_pip_flex: 0.25, ring_dip_flex: 0.25}
    little_s1: {little_mcp_flex: 0.25, little_pip_flex: 0.25, little_dip_flex: 0.25}
