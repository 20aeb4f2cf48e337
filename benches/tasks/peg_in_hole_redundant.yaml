name: peg_in_hole_redundant
description: >-
  peg_in_hole (config/tasks) with a mark on the bore's axis that the peg's
  axis must pass through, as a cautious drawing adds it: redundant, and
  1e-11 m off the axis in the plate's model (rounding). 1 DOF, the turn
  about the axis, as in the clean task; the faces' open sense leaves the
  same dead branch. Its redundant twin (benches/solver.rs).
mobile:
  name: peg
  elements:
    - { id: axis, kind: line, point: [0, 0, 0], direction: [0, 0, 1] }
    - { id: shoulder, kind: plane, point: [0, 0, 0.02], normal: [0, 0, 1] }
fixed:
  - name: plate
    pose: { position: [0.4, 0.1, 0.0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: bore, kind: line, point: [0.05, 0.03, 0], direction: [0, 0, 1] }
      - { id: top, kind: plane, point: [0, 0, 0.01], normal: [0, 0, 1] }
      - { id: mark, kind: point, point: [0.05000000001, 0.03, -0.005] }
constraints:
  - { relation: coincident, mobile: axis, fixed: bore, sense: aligned }
  - { relation: coincident, mobile: shoulder, fixed: top, sense: either }
  - { relation: coincident, mobile: axis, fixed: mark }
reference: { position: [0.45, 0.13, 0.0], orientation: [0, 0, 0, 1] }
