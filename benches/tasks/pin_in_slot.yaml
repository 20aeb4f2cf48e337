name: pin_in_slot
description: >-
  A carriage whose underside lies on a table and whose pin runs in a slot
  cut 3 cm into the table top: the pin's point on the slot's centre line,
  the underside on the top. 2 DOF (slide along the slot, turn about the
  pin); the underside's open sense leaves a dead branch (the carriage
  upside down, its pin 3 cm above the top). The clean twin of
  pin_in_slot_redundant (benches/solver.rs).
mobile:
  name: carriage
  elements:
    - { id: underside, kind: plane, point: [0, 0, 0], normal: [0, 0, -1] }
    - { id: pin, kind: point, point: [0.1, 0.05, -0.03] }
fixed:
  - name: table
    pose: { position: [0.0, 0.0, 0.0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: top, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: slot, kind: line, point: [0, 0.2, -0.03], direction: [1, 0, 0] }
constraints:
  - { relation: coincident, mobile: underside, fixed: top, sense: either }
  - { relation: coincident, mobile: pin, fixed: slot }
reference: { position: [0.3, 0.15, 0.0], orientation: [0, 0, 0, 1] }
