name: six_points_321_redundant
description: >-
  six_points_321 as CAD data and a cautious drawing give it: a fourth pin
  under the part (in the part's model 1e-11 m off the underside plane the
  other three span: rounding), and the underside face's plane parallel to
  the table (its normal rounded by 1e-12), both redundant. The same four
  poses, within the rounding. The redundant twin of six_points_321.yaml
  (benches/solver.rs).
mobile:
  name: block
  elements:
    - { id: under_a, kind: point, point: [0.02, 0.02, 0] }
    - { id: under_b, kind: point, point: [0.18, 0.02, 0] }
    - { id: under_c, kind: point, point: [0.10, 0.13, 0] }
    - { id: side_a, kind: point, point: [0.03, 0, 0.05] }
    - { id: side_b, kind: point, point: [0.17, 0, 0.05] }
    - { id: end, kind: point, point: [0, 0.075, 0.05] }
    - { id: under_d, kind: point, point: [0.10, 0.06, 1.0e-11] }
    - { id: underside, kind: plane, point: [0, 0, 0], normal: [1.0e-12, 0, -1] }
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
  - { relation: coincident, mobile: under_d, fixed: table }
  - { relation: parallel, mobile: underside, fixed: table, sense: either }
reference: { position: [0.4, -0.1, 0.02], orientation: [0, 0, 0.1305262, 0.9914449] }
