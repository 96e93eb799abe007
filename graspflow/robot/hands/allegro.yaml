name: allegro
title: Wonik Allegro Hand V3 (right)
source: MuJoCo Menagerie wonik_allegro (BSD-2-Clause); joint ranges and position servos as the model states them
model: {menagerie: wonik_allegro, entry: right_hand}
# Fingers point along the model's +x at the zero posture and flex towards +z; the thumb is on -y.
palm: {body: palm, distal: [1, 0, 0], dorsal: [0, 0, -1]}
# The left model (allegro_left) is the mirror image, with the same names; its finger spread joints turn
# the other way (a right hand's j0 at +v and the left's at -v are mirror images).
left:
  model: {menagerie: wonik_allegro, entry: left_hand}
  negate: [ffj0, mfj0, rfj0]
digits:
  thumb: {tip_body: th_tip, base_joint: thj0}
  index: {tip_body: ff_tip, base_joint: ffj1}
  middle: {tip_body: mf_tip, base_joint: mfj1}
  ring: {tip_body: rf_tip, base_joint: rfj1}
# Joint j0 turns a finger about its own long axis when straight and spreads it once flexed (radial positive);
# the thumb's thj0 swings it palmar (opposition), thj1 turns it, thj2 and thj3 flex it.
# Enveloping closes the flexion servos (j1-j3 of the fingers, j2-j3 of the thumb).
envelope: {ffa1: 1, ffa2: 1, ffa3: 1, mfa1: 1, mfa2: 1, mfa3: 1, rfa1: 1, rfa2: 1, rfa3: 1, tha2: 1, tha3: 1}
joint_map:
  human:
    ffj0: {index_mcp_abd: 1.0}
    ffj1: {index_mcp_flex: 1.0}
    ffj2: {index_pip_flex: 1.0}
    ffj3: {index_dip_flex: 1.0}
    mfj0: {middle_mcp_abd: 1.0}
    mfj1: {middle_mcp_flex: 1.0}
    mfj2: {middle_pip_flex: 1.0}
    mfj3: {middle_dip_flex: 1.0}
    rfj0: {ring_mcp_abd: 1.0}
    rfj1: {ring_mcp_flex: 1.0}
    rfj2: {ring_pip_flex: 1.0}
    rfj3: {ring_dip_flex: 1.0}
    thj0: {thumb_cmc_abd: 1.0}
    thj1: {thumb_cmc_rot: 1.0}
    thj2: {thumb_mcp_flex: 1.0}
    thj3: {thumb_ip_flex: 1.0}
