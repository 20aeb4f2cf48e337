name: six_points_321
description: >-
  The 3-2-1 locating principle with six point contacts, as a fixture
  drawing has it: three pins of the part's underside on the table, two of
  its long side on the back rail, one of its end on the stop. 0 DOF. Point
  contacts do not fix the side of a plane, so the solver also finds the
  part mirrored through the table, the rail or the stop where a rotation
  can do it; each pose it returns satisfies all six contacts. The clean
  twin of six_points_321_redundant.yaml (benches/solver.rs; benches/tasks keeps the tasks only the benchmarks use).
mobile:
  name: block
  elements:
    - { id: under_a, kind: point, point: [0.02, 0.02, 0] }
    - { id: under_b, kind: point, point: [0.18, 0.02, 0] }
    - { id: under_c, kind: point, point: [0.10, 0.13, 0] }
    - { id: side_a, kind: point, point: [0.03, 0, 0.05] }
    - { id: side_b, kind: point, point: [0.17, 0, 0.05] }
    - { id: end, kind: point, point: [0, 0.075, 0.05] }
fixed:
  - name: fixture
    pose: { position: [0.4, -0.1, 0.02], orientation: [0, 0, 0.1305262, 0.9914449] }
    elements:
      - { id: table, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: rail, kind: plane, point: [0, 0, 0], normal: [0, 1, 0] }
      - { id: stop, kind: plane, point: [0, 0, 0], normal: [1, 0, 0] }
constraints:
  - { relation: coincident, mobile: under_a, fixed: table }
  - { relation: coincident, mobile: under_b, fixed: table }
  - { relation: coincident, mobile: under_c, fixed: table }
  - { relation: coincident, mobile: side_a, fixed: rail }
  - { relation: coincident, mobile: side_b, fixed: rail }
  - { relation: coincident, mobile: end, fixed: stop }
reference: { position: [0.4, -0.1, 0.02], orientation: [0, 0, 0.1305262, 0.9914449] }
