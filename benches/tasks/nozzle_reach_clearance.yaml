name: nozzle_reach_clearance
description: >-
  A nozzle held at a fixed attitude (its axis parallel to a fixed axis,
  its flat face parallel to a fixed face) whose tip keeps a reach of
  0.295 m from a landmark and a clearance of 0.254 m from a pipe's axis.
  The tip's sphere and cylinder meet in a space curve: 1 DOF, one loop
  per attitude (issue #27: before the curve was a closed-form piece, the
  numeric stage described it in local charts and did not claim all).
  Built from the pose q = [0.100296, 0.200593, -0.150444, 0.962845],
  t = [0.55, 0.2, 0.4].
mobile:
  name: nozzle
  elements:
    - { id: axis, kind: line, point: [0, 0, 0], direction: [0, 0, 1] }
    - { id: face, kind: plane, point: [0, 0, 0], normal: [1, 0, 0] }
    - { id: tip, kind: point, point: [0, 0, 0.12] }
fixed:
  - name: cell
    elements:
      - { id: guide, kind: line, point: [0, 0, 0], direction: [0.3561009958756664, -0.2534956241826778, 0.8994064983402072] }
      - { id: datum, kind: plane, point: [0, 0, 0], normal: [0.8742581229252591, -0.249471884116286, -0.41645709687154203] }
      - { id: landmark, kind: point, point: [0.7, 0.35, 0.3] }
      - { id: pipe, kind: line, point: [0.3, 0.0, 0.5], direction: [0.19518001458970663, 0.9759000729485331, 0.09759000729485331] }
constraints:
  - { relation: parallel, mobile: axis, fixed: guide, sense: aligned }
  - { relation: parallel, mobile: face, fixed: datum, sense: aligned }
  - { relation: distance, mobile: tip, fixed: landmark, value: 0.295452132466864 }
  - { relation: distance, mobile: tip, fixed: pipe, value: 0.25417251797607 }
reference: { position: [0.55, 0.2, 0.4], orientation: [0.10029631182640406, 0.2005926236528081, -0.15044446773960607, 0.9628445935334788] }
