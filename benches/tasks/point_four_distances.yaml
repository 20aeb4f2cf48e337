name: point_four_distances
description: >-
  point_three_distances with a fourth measured distance, to a point
  whose CAD position is 1e-11 m off (rounding): the fourth sphere picks
  one of the two points and the four meet only within the rounding. Its
  redundant twin (benches/solver.rs).
mobile:
  name: probe
  elements:
    - { id: tip, kind: point, point: [0.1, 0.05, 0] }
fixed:
  - name: stand
    pose: { position: [0, 0, 0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: a, kind: point, point: [0, 0, 0] }
      - { id: b, kind: point, point: [0.5, 0, 0] }
      - { id: c, kind: point, point: [0, 0.5, 0] }
      - { id: d, kind: point, point: [0.40000000001, 0.4, 0.3] }
constraints:
  - { relation: distance, mobile: tip, fixed: a, value: 0.3905124837953327 }
  - { relation: distance, mobile: tip, fixed: b, value: 0.32015621187164245 }
  - { relation: distance, mobile: tip, fixed: c, value: 0.45 }
  - { relation: distance, mobile: tip, fixed: d, value: 0.26925824035672524 }
reference: { position: [0.2, 0.15, 0.1], orientation: [0, 0, 0, 1] }
