name: leap
title: LEAP Hand (right)
source: MuJoCo Menagerie leap_hand (MIT); box collision shapes and position servos as in the model
model: {menagerie: leap_hand, entry: right_hand}
# Fingers point along the model's +x at the zero posture and flex towards +z; the thumb is on -y.
palm: {body: palm, distal: [1, 0, 0], dorsal: [0, 0, -1]}
digits:
  thumb: {tip_body: th_ds, base_joint: th_cmc}
  index: {tip_body: if_ds, base_joint: if_mcp}
  middle: {tip_body: mf_ds, base_joint: mf_mcp}
  ring: {tip_body: rf_ds, base_joint: rf_mcp}
# The MCP flexes before it spreads (`*_rot`, ulnar positive); th_cmc swings the thumb palmar,
# th_axl turns it, th_mcp and th_ipl flex it.
# Enveloping closes the flexion servos (MCP, PIP, DIP of the fingers; the thumb's MCP and IP).
envelope: {if_mcp_act: 1, if_pip_act: 1, if_dip_act: 1, mf_mcp_act: 1, mf_pip_act: 1, mf_dip_act: 1, rf_mcp_act: 1,
           rf_pip_act: 1, rf_dip_act: 1, th_mcp_act: 1, th_ipl_act: 1}
joint_map:
  human:
    if_mcp: {index_mcp_flex: 1.0}
    if_rot: {index_mcp_abd: -1.0}
    if_pip: {index_pip_flex: 1.0}
    if_dip: {index_dip_flex: 1.0}
    mf_mcp: {middle_mcp_flex: 1.0}
    mf_rot: {middle_mcp_abd: -1.0}
    mf_pip: {middle_pip_flex: 1.0}
    mf_dip: {middle_dip_flex: 1.0}
    rf_mcp: {ring_mcp_flex: 1.0}
    rf_rot: {ring_mcp_abd: -1.0}
    rf_pip: {ring_pip_flex: 1.0}
    rf_dip: {ring_dip_flex: 1.0}
    th_cmc: {thumb_cmc_abd: 1.0}
    th_axl: {thumb_cmc_rot: 1.0}
    th_mcp: {thumb_mcp_flex: 1.0}
    th_ipl: {thumb_ip_flex: 1.0}
