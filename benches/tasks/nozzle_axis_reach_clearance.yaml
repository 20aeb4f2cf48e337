name: nozzle_axis_reach_clearance
description: >-
  A nozzle whose axis is held parallel to a fixed axis (free to turn
  about it) and whose tip, 0.05 m off that axis, keeps a reach of
  0.276 m from a landmark and a clearance of 0.301 m from a pipe's axis.
  At each rotation the tip's sphere and cylinder meet in a space curve:
  2 DOF, the rotation and a place on one loop. The tip's constraints are
  all on one point, so the loops built at one rotation serve every other
  one, moved (issue #27). Built from the pose q = [0.100296, 0.200593,
  -0.150444, 0.962845], t = [0.55, 0.2, 0.4].
mobile:
  name: nozzle
  elements:
    - { id: axis, kind: line, point: [0, 0, 0], direction: [0, 0, 1] }
    - { id: tip, kind: point, point: [0.05, 0, 0.12] }
fixed:
  - name: cell
    elements:
      - { id: guide, kind: line, point: [0, 0, 0], direction: [0.3561009958756664, -0.2534956241826778, 0.8994064983402072] }
      - { id: landmark, kind: point, point: [0.7, 0.35, 0.3] }
      - { id: pipe, kind: line, point: [0.3, 0.0, 0.5], direction: [0.19518001458970663, 0.9759000729485331, 0.09759000729485331] }
constraints:
  - { relation: parallel, mobile: axis, fixed: guide, sense: aligned }
  - { relation: distance, mobile: tip, fixed: landmark, value: 0.2761441616771344 }
  - { relation: distance, mobile: tip, fixed: pipe, value: 0.30106126908973185 }
reference: { position: [0.55, 0.2, 0.4], orientation: [0.10029631182640406, 0.2005926236528081, -0.15044446773960607, 0.9628445935334788] }
