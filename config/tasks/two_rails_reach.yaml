name: two_rails_reach
description: >-
  A carriage whose two runners ride on two fixed rails (each a point on a
  line) while its tool tip keeps a reach of 0.266 m from a fixed landmark.
  1 DOF; the tip's sphere couples rotation and translation in a way the
  rewriting rules leave without closed form, so the numeric stage describes
  the subspace in a local chart (parameter n1). Built from the pose
  q = [0.102598, 0.205196, 0.307794, 0.923381], t = [0.4, 0.1, 0.3].
mobile:
  name: carriage
  elements:
    - { id: runner_a, kind: point, point: [0, 0, 0] }
    - { id: runner_b, kind: point, point: [0.2, 0, 0] }
    - { id: tip, kind: point, point: [0.1, 0.15, 0] }
fixed:
  - name: cell
    pose: { position: [0, 0, 0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: rail_a, kind: line, point: [0.4, 0.1, 0.3], direction: [1, 0, 0.2] }
      - { id: rail_b, kind: line, point: [0.545263157895, 0.222105263158, 0.236842105263], direction: [0.1, 1, 0] }
      - { id: landmark, kind: point, point: [0.3, 0.5, 0.2] }
constraints:
  - { relation: coincident, mobile: runner_a, fixed: rail_a }
  - { relation: coincident, mobile: runner_b, fixed: rail_b }
  - { relation: distance, mobile: tip, fixed: landmark, value: 0.26611236249690506 }
reference: { position: [0.4, 0.1, 0.3], orientation: [0.102598, 0.205196, 0.307794, 0.923381] }
