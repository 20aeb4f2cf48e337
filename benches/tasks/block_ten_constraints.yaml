name: block_ten_constraints
description: >-
  Ten consistent constraints on one block, over-constrained as a drawing
  that dimensions everything: the six 3-2-1 contacts of six_points_321,
  its underside parallel to the table, its top corner 0.1 m above it, its
  end face perpendicular to the rail, and its bottom long edge on the line
  where the table meets the rail. 0 DOF (benches/solver.rs: a 10-constraint
  set).
mobile:
  name: block
  elements:
    - { id: under_a, kind: point, point: [0.02, 0.02, 0] }
    - { id: under_b, kind: point, point: [0.18, 0.02, 0] }
    - { id: under_c, kind: point, point: [0.10, 0.13, 0] }
    - { id: side_a, kind: point, point: [0.03, 0, 0.05] }
    - { id: side_b, kind: point, point: [0.17, 0, 0.05] }
    - { id: end, kind: point, point: [0, 0.075, 0.05] }
    - { id: underside, kind: plane, point: [0, 0, 0], normal: [0, 0, -1] }
    - { id: top_corner, kind: point, point: [0.2, 0.15, 0.1] }
    - { id: end_face, kind: plane, point: [0, 0, 0], normal: [-1, 0, 0] }
    - { id: long_edge, kind: line, point: [0, 0, 0], direction: [1, 0, 0] }
fixed:
  - name: fixture
    pose: { position: [0.4, -0.1, 0.02], orientation: [0, 0, 0.1305262, 0.9914449] }
    elements:
      - { id: table, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: rail, kind: plane, point: [0, 0, 0], normal: [0, 1, 0] }
      - { id: stop, kind: plane, point: [0, 0, 0], normal: [1, 0, 0] }
      - { id: corner_line, kind: line, point: [0, 0, 0], direction: [1, 0, 0] }
constraints:
  - { relation: coincident, mobile: under_a, fixed: table }
  - { relation: coincident, mobile: under_b, fixed: table }
  - { relation: coincident, mobile: under_c, fixed: table }
  - { relation: coincident, mobile: side_a, fixed: rail }
  - { relation: coincident, mobile: side_b, fixed: rail }
  - { relation: coincident, mobile: end, fixed: stop }
  - { relation: parallel, mobile: underside, fixed: table, sense: either }
  - { relation: distance, mobile: top_corner, fixed: table, value: 0.1, side: positive }
  - { relation: perpendicular, mobile: end_face, fixed: rail }
  - { relation: coincident, mobile: long_edge, fixed: corner_line, sense: either }
reference: { position: [0.4, -0.1, 0.02], orientation: [0, 0, 0.1305262, 0.9914449] }
