name: door_hinge
description: >-
  A door on a hinge (its axis on the fixed hinge line: a turn about it and a
  height along it, or the door upside down), its lower corner resting on a
  sloping floor (which fixes the height for each turn) and its handle at
  1.2 m from a fixed point (a condition on the turn alone, with a few
  roots). The rotation is a one-angle family; the certified search finds
  every turn where the handle reaches and proves there is no other.
  Built from the pose q = [0, 0, 0.198669330795, 0.980066577841]
  (0.4 rad about z), t = [0, 0, 0.1], which is among the solutions.
mobile:
  name: door
  elements:
    - { id: hinge, kind: line, point: [0, 0, 0], direction: [0, 0, 1] }
    - { id: handle, kind: point, point: [0.8, 0.05, 1.0] }
    - { id: corner, kind: point, point: [0.9, 0, -1.0] }
fixed:
  - name: frame
    pose: { position: [0, 0, 0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: hinge_pin, kind: line, point: [0, 0, 0], direction: [0, 0, 1] }
      - { id: reach_point, kind: point, point: [1.773918965678, 0.885858267342, 1.311308217518] }
      - { id: floor, kind: plane, point: [0.828954894603, 0.350476508078, -0.9], normal: [0.25, -0.4, 1.0] }
constraints:
  - { relation: coincident, mobile: hinge, fixed: hinge_pin }
  - { relation: distance, mobile: handle, fixed: reach_point, value: 1.2 }
  - { relation: coincident, mobile: corner, fixed: floor }
reference: { position: [0, 0, 0], orientation: [0, 0, 0, 1] }
