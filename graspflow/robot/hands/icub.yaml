name: icub
title: iCub hand (right), 9 motors and 19 joints, built by graspflow
source: >-
  graspflow.robot.builders.icub: the kinaesthetic paper's section II-A and the iCub Grasp Dataset for the motors and
  couplings, Schmitz et al. 2010 for the hand's size; the digits' proportions are graspflow's nominal human ones
model: {builder: icub}
# Built in the human palm frame: x distal, z dorsal, the thumb on +y.
palm: {body: palm, distal: [1, 0, 0], dorsal: [0, 0, 1]}
digits:
  thumb: {tip_body: thumb_distal, base_joint: thumb_proximal}
  index: {tip_body: index_distal, base_joint: index_proximal}
  middle: {tip_body: middle_distal, base_joint: middle_proximal}
  ring: {tip_body: ring_distal, base_joint: ring_proximal}
  little: {tip_body: little_distal, base_joint: little_proximal}
# Enveloping closes the seven flexion motors (spread and opposition keep the preshape's values).
envelope: {thumb_proximal: 1, thumb_distal: 1, index_proximal: 1, index_distal: 1, middle_proximal: 1,
           middle_distal: 1, pinky: 1}
# The tables name the motors' leader joints; the coupled joints follow them (the model's equalities).
joint_map:
  human:
    index_abd: {index_mcp_abd: 1.0}
    thumb_oppose: {thumb_cmc_abd: 1.0}
    thumb_proximal: {thumb_cmc_flex: 1.0}
    thumb_middle: {thumb_mcp_flex: 0.5, thumb_ip_flex: 0.5}
    index_proximal: {index_mcp_flex: 1.0}
    index_middle: {index_pip_flex: 0.5, index_dip_flex: 0.5}
    middle_proximal: {middle_mcp_flex: 1.0}
    middle_middle: {middle_pip_flex: 0.5, middle_dip_flex: 0.5}
    # one motor for ring and little: the mean of their six flexions
    ring_proximal:
      ring_mcp_flex: 0.16666666666666666
      ring_pip_flex: 0.16666666666666666
      ring_dip_flex: 0.16666666666666666
      little_mcp_flex: 0.16666666666666666
      little_pip_flex: 0.16666666666666666
      little_dip_flex: 0.16666666666666666
  # an encoder value is the sum of the joints its motor drives (spread: index one third of it)
  icub9:
    index_abd: {fingers_mcp_abd: 0.3333333333333333}
    thumb_oppose: {thumb_cmc_opp: 1.0}
    thumb_proximal: {thumb_mcp_flex: 1.0}
    thumb_middle: {thumb_ip_flex: 0.5}
    index_proximal: {index_mcp_flex: 1.0}
    index_middle: {index_pip_flex: 0.5}
    middle_proximal: {middle_mcp_flex: 1.0}
    middle_middle: {middle_pip_flex: 0.5}
    ring_proximal: {ringlittle_all_flex: 0.3333333333333333}
