# Reference postures of classical grasp types in graspflow's joint names (degrees, right hand,
# conventions of docs/hand_conventions.md: flexion positive, abduction positive towards the thumb side).
#
# Source: the grasp types and their descriptions are those of Cutkosky (1989), "On grasp choice, grasp
# models, and the design of hands for manufacturing tasks", IEEE Trans. Robot. Autom. 5(3), Fig. 4,
# plus three types of Feix et al. (2016), "The GRASP taxonomy of human grasp types", IEEE THMS 46(1).
# Neither paper tabulates joint angles: the numbers below are graspflow's estimates of a typical adult
# hand holding a mid-sized object of each type, written from those descriptions and pictures. They name
# eigenspaces (nearest reference); they are not ground truth for anything.
#
# Per type: fingers = [mcp_flex, pip_flex, dip_flex] for index, middle, ring, little (one list for all
# four, or a mapping per digit); abduction = mcp_abd per digit; cmc = ring/little cmc_flex;
# thumb = [cmc_flex, cmc_abd, cmc_rot, mcp_flex, mcp_abd, ip_flex]; aliases = other names of the type.
source: "Cutkosky 1989 (Fig. 4) and Feix et al. 2016; joint angles estimated by graspflow from their descriptions"
types:
  large_diameter:
    taxonomy: cutkosky1989
    kind: power
    fingers: [30, 35, 20]
    abduction: {index: 5, middle: 0, ring: -5, little: -10}
    cmc: {ring: 8, little: 12}
    thumb: [30, 55, 25, 10, 0, 10]
  small_diameter:
    taxonomy: cutkosky1989
    kind: power
    fingers: [65, 85, 55]
    abduction: {index: 0, middle: 0, ring: -2, little: -4}
    cmc: {ring: 12, little: 18}
    thumb: [55, 40, 50, 35, 0, 40]
  medium_wrap:
    taxonomy: cutkosky1989
    kind: power
    fingers: [50, 65, 40]
    abduction: {index: 2, middle: 0, ring: -3, little: -5}
    cmc: {ring: 10, little: 15}
    thumb: [50, 45, 40, 25, 0, 30]
  adducted_thumb:
    taxonomy: cutkosky1989
    kind: power
    fingers: [45, 60, 40]
    abduction: {index: 2, middle: 0, ring: -3, little: -5}
    cmc: {ring: 10, little: 15}
    thumb: [10, 10, 5, 5, 0, 5]
  light_tool:
    taxonomy: cutkosky1989
    kind: power
    fingers: {index: [35, 40, 20], middle: [55, 70, 45], ring: [60, 75, 50], little: [60, 75, 50]}
    abduction: {index: 3, middle: 0, ring: -3, little: -5}
    cmc: {ring: 10, little: 15}
    thumb: [40, 35, 35, 20, 0, 15]
  power_sphere:
    taxonomy: cutkosky1989
    aliases: [sphere]
    kind: power
    fingers: [35, 40, 25]
    abduction: {index: 12, middle: 2, ring: -10, little: -15}
    cmc: {ring: 15, little: 22}
    thumb: [35, 60, 45, 15, 0, 15]
  power_disk:
    taxonomy: cutkosky1989
    kind: power
    fingers: [25, 30, 15]
    abduction: {index: 15, middle: 3, ring: -12, little: -15}
    cmc: {ring: 12, little: 20}
    thumb: [25, 65, 40, 10, 0, 10]
  thumb_4_finger:
    taxonomy: cutkosky1989
    kind: precision
    fingers: [40, 15, 5]
    abduction: {index: 2, middle: 0, ring: -2, little: -4}
    cmc: {ring: 2, little: 4}
    thumb: [45, 55, 50, 10, 0, 5]
  thumb_3_finger:
    taxonomy: cutkosky1989
    kind: precision
    fingers: {index: [45, 20, 10], middle: [45, 20, 10], ring: [45, 25, 10], little: [70, 80, 50]}
    abduction: {index: 2, middle: 0, ring: -2, little: -4}
    cmc: {ring: 5, little: 12}
    thumb: [50, 55, 50, 12, 0, 8]
  thumb_2_finger:
    taxonomy: cutkosky1989
    kind: precision
    fingers: {index: [40, 25, 10], middle: [40, 25, 10], ring: [65, 80, 50], little: [70, 80, 50]}
    abduction: {index: 2, middle: 0, ring: -2, little: -4}
    cmc: {ring: 8, little: 12}
    thumb: [50, 55, 50, 12, 0, 10]
  thumb_index:
    taxonomy: cutkosky1989
    kind: precision
    fingers: {index: [40, 35, 20], middle: [60, 70, 45], ring: [70, 80, 50], little: [70, 80, 50]}
    abduction: {index: 0, middle: 0, ring: -2, little: -4}
    cmc: {ring: 5, little: 10}
    thumb: [45, 45, 50, 15, 0, 20]
  precision_sphere:
    taxonomy: cutkosky1989
    kind: precision
    fingers: [35, 35, 20]
    abduction: {index: 10, middle: 2, ring: -8, little: -12}
    cmc: {ring: 10, little: 15}
    thumb: [40, 60, 50, 15, 0, 15]
  precision_disk:
    taxonomy: cutkosky1989
    kind: precision
    fingers: [30, 25, 10]
    abduction: {index: 14, middle: 3, ring: -10, little: -14}
    cmc: {ring: 8, little: 14}
    thumb: [30, 65, 45, 10, 0, 10]
  tripod:
    taxonomy: cutkosky1989
    kind: precision
    fingers: {index: [40, 40, 20], middle: [40, 45, 25], ring: [60, 70, 45], little: [65, 75, 45]}
    abduction: {index: 3, middle: -3, ring: -3, little: -5}
    cmc: {ring: 5, little: 10}
    thumb: [45, 50, 45, 15, 0, 20]
  lateral_pinch:
    taxonomy: cutkosky1989
    kind: intermediate
    fingers: {index: [50, 70, 40], middle: [65, 80, 50], ring: [70, 85, 55], little: [70, 85, 55]}
    abduction: {index: 0, middle: 0, ring: -2, little: -4}
    cmc: {ring: 8, little: 12}
    thumb: [15, 20, 15, 20, 0, 15]
  tip_pinch:
    taxonomy: feix2016
    kind: precision
    fingers: {index: [45, 55, 35], middle: [60, 70, 45], ring: [70, 80, 50], little: [70, 80, 50]}
    abduction: {index: 0, middle: 0, ring: -2, little: -4}
    cmc: {ring: 5, little: 10}
    thumb: [50, 45, 55, 20, 0, 30]
  palmar_pinch:
    taxonomy: feix2016
    kind: precision
    fingers: {index: [40, 20, 5], middle: [60, 70, 45], ring: [65, 75, 50], little: [65, 75, 50]}
    abduction: {index: 0, middle: 0, ring: -2, little: -4}
    cmc: {ring: 5, little: 10}
    thumb: [45, 45, 50, 10, 0, 5]
  index_finger_extension:
    taxonomy: feix2016
    kind: power
    fingers: {index: [15, 10, 5], middle: [60, 75, 50], ring: [65, 80, 50], little: [65, 80, 50]}
    abduction: {index: 0, middle: 0, ring: -3, little: -5}
    cmc: {ring: 10, little: 15}
    thumb: [35, 35, 35, 20, 0, 15]
