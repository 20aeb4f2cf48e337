name: pin_in_slot_redundant
description: >-
  pin_in_slot with the pin also on the slot's floor, as a cautious drawing
  adds it: implied by the pin on the centre line, which lies in the floor,
  save that the table's model puts the line 1e-11 m below the floor
  (rounding). The same 2 DOF and dead branch as the clean twin
  (benches/solver.rs).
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
      - { id: slot, kind: line, point: [0, 0.2, -0.03000000001], direction: [1, 0, 0] }
      - { id: floor, kind: plane, point: [0, 0.2, -0.03], normal: [0, 0, 1] }
constraints:
  - { relation: coincident, mobile: underside, fixed: top, sense: either }
  - { relation: coincident, mobile: pin, fixed: slot }
  - { relation: coincident, mobile: pin, fixed: floor }
reference: { position: [0.3, 0.15, 0.0], orientation: [0, 0, 0, 1] }
