name: point_three_distances
description: >-
  A probe's tip at measured distances from three fixed points
  (trilateration): any rotation about either of the two points the
  spheres share (3 DOF each). The clean twin of
  point_four_distances.yaml (benches/solver.rs).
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
constraints:
  - { relation: distance, mobile: tip, fixed: a, value: 0.3905124837953327 }
  - { relation: distance, mobile: tip, fixed: b, value: 0.32015621187164245 }
  - { relation: distance, mobile: tip, fixed: c, value: 0.45 }
reference: { position: [0.2, 0.15, 0.1], orientation: [0, 0, 0, 1] }
