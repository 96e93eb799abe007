name: shadow
title: Shadow Dexterous Hand E3M5 (right)
source: >-
  MuJoCo Menagerie shadow_hand (Apache-2.0); J1 and J2 of each finger are driven together by one tendon servo
  (its control is J1 + J2), as in the model
model: {menagerie: shadow_hand, entry: right_hand}
# Fingers point along the model's +x at the zero posture and flex towards +z; the thumb is on -y.
palm: {body: rh_palm, distal: [1, 0, 0], dorsal: [0, 0, -1]}
# The left model (shadow_left) is the exact mirror image at the same joint values, its names lh_ for rh_.
left:
  model: {menagerie: shadow_hand, entry: left_hand}
  rename: {rh_: lh_}
digits:
  thumb: {tip_body: rh_thdistal, base_joint: rh_THJ5}
  index: {tip_body: rh_ffdistal, base_joint: rh_FFJ3}
  middle: {tip_body: rh_mfdistal, base_joint: rh_MFJ3}
  ring: {tip_body: rh_rfdistal, base_joint: rh_RFJ3}
  little: {tip_body: rh_lfdistal, base_joint: rh_LFJ3}
# The wrist moves the palm frame itself: set from the human wrist by the table, never by the tips.
fixed_joints: [rh_WRJ1, rh_WRJ2]
# J4 spreads the first and middle fingers ulnar when positive, the ring and little fingers radial;
# WRJ2 deviates radially when positive (the human wrist_dev is ulnar positive).
# Enveloping closes the flexion servos (J0 is the J1 + J2 tendon); the thumb's J2 and J1 flex it.
envelope: {rh_A_THJ2: 1, rh_A_THJ1: 1, rh_A_FFJ3: 1, rh_A_FFJ0: 1, rh_A_MFJ3: 1, rh_A_MFJ0: 1, rh_A_RFJ3: 1,
           rh_A_RFJ0: 1, rh_A_LFJ3: 1, rh_A_LFJ0: 1}
# The open hand: at zero the thumb lies along the index in front of the palm, where a side approach puts the
# object (1.6-2.7 mm inside the cuboid, receiver, fencing handle and banana at the grasp pose), so that any
# thumb opposition of a preshape sweeps through the object and pushes it off the palm. Open, THJ5 and THJ4 are
# at their model limits (-60 and 70 degrees): the thumb-index fingertip aperture is the widest the thumb's range
# gives (231 mm against 129 mm at zero; a 5-degree scan of both), and the thumb points radially out of the palm.
open: {rh_THJ5: -1.0472, rh_THJ4: 1.22173}
joint_map:
  human:
    rh_WRJ1: {wrist_flex: 1.0}
    rh_WRJ2: {wrist_dev: -1.0}
    rh_FFJ4: {index_mcp_abd: -1.0}
    rh_FFJ3: {index_mcp_flex: 1.0}
    rh_FFJ2: {index_pip_flex: 1.0}
    rh_FFJ1: {index_dip_flex: 1.0}
    rh_MFJ4: {middle_mcp_abd: -1.0}
    rh_MFJ3: {middle_mcp_flex: 1.0}
    rh_MFJ2: {middle_pip_flex: 1.0}
    rh_MFJ1: {middle_dip_flex: 1.0}
    rh_RFJ4: {ring_mcp_abd: 1.0}
    rh_RFJ3: {ring_mcp_flex: 1.0}
    rh_RFJ2: {ring_pip_flex: 1.0}
    rh_RFJ1: {ring_dip_flex: 1.0}
    rh_LFJ5: {little_cmc_flex: 1.0}
    rh_LFJ4: {little_mcp_abd: 1.0}
    rh_LFJ3: {little_mcp_flex: 1.0}
    rh_LFJ2: {little_pip_flex: 1.0}
    rh_LFJ1: {little_dip_flex: 1.0}
    rh_THJ5: {thumb_cmc_flex: 1.0}
    rh_THJ4: {thumb_cmc_abd: 1.0}
    rh_THJ3: {thumb_mcp_abd: 1.0}
    rh_THJ2: {thumb_mcp_flex: 1.0}
    rh_THJ1: {thumb_ip_flex: 1.0}
