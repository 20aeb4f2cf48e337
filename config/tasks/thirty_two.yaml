name: thirty_two
description: >-
  A fully constrained five-constraint problem with 32 distinct solutions
  (like the paper's benchmark): plane ∥ plane (either sense: 2), line–line
  angle (2 rotations about the normal each), and three point–plane
  distances (either side each: 2 × 2 × 2).
mobile:
  name: part
  elements:
    - { id: face, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
    - { id: edge, kind: line, point: [0, 0, 0], direction: [1, 0, 0] }
    - { id: tip, kind: point, point: [0.1, 0.2, 0.3] }
fixed:
  - name: fixture
    elements:
      - { id: table, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: guide, kind: line, point: [0, 0, 0], direction: [0.5403023, 0.8414710, 0] }
      - { id: wall_x, kind: plane, point: [0.5, 0, 0], normal: [1, 0.2, 0] }
      - { id: wall_y, kind: plane, point: [0, -0.4, 0], normal: [0, 1, 0.3] }
      - { id: roof, kind: plane, point: [0, 0, 0.8], normal: [0.1, 0, 1] }
constraints:
  - { relation: parallel, mobile: face, fixed: table }
  - { relation: angle, mobile: edge, fixed: guide, value: 0.5 }
  - { relation: distance, mobile: tip, fixed: wall_x, value: 0.3 }
  - { relation: distance, mobile: tip, fixed: wall_y, value: 0.2 }
  - { relation: distance, mobile: tip, fixed: roof, value: 0.25 }
