name: peg_in_hole
description: >-
  A peg in a hole: the peg's axis on the hole's axis (same direction) and
  the peg's shoulder face on the plate's top face, the face's sense left
  open as CAD exports it. 1 DOF (the turn about the axis). The branch with
  the faces opposed asks the axis to be aligned and reversed at once: a
  dead branch that the rotational constraints themselves rule out, with
  no search.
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
constraints:
  - { relation: coincident, mobile: axis, fixed: bore, sense: aligned }
  - { relation: coincident, mobile: shoulder, fixed: top, sense: either }
reference: { position: [0.45, 0.13, 0.0], orientation: [0, 0, 0, 1] }
