name: tray_cup
description: >-
  Two mobile objects, positioned in turn: a tray on a table, 0.1 m behind
  the table's front edge and 0.05 m in from its left edge (well-constrained),
  then a cup standing on the tray with its centre on the tray's marked spot
  (free to turn about its own axis: 1 DOF). The cup's constraints refer to
  the tray's elements, so the tray is positioned first.
mobiles:
  - name: cup
    elements:
      - { id: cup_bottom, kind: plane, point: [0, 0, 0], normal: [0, 0, -1] }
      - { id: cup_centre, kind: point, point: [0, 0, 0] }
  - name: tray
    elements:
      - { id: tray_bottom, kind: plane, point: [0, 0, 0], normal: [0, 0, -1] }
      - { id: tray_top, kind: plane, point: [0, 0, 0.02], normal: [0, 0, 1] }
      - { id: tray_front, kind: plane, point: [0, 0, 0], normal: [0, -1, 0] }
      - { id: tray_corner, kind: point, point: [0, 0, 0] }
      - { id: tray_spot, kind: line, point: [0.3, 0.15, 0.02], direction: [0, 0, 1] }
fixed:
  - name: table
    pose: { position: [1.0, 0.0, 0.0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: table_top, kind: plane, point: [0, 0, 0.75], normal: [0, 0, 1] }
      - { id: table_front, kind: plane, point: [0, 0, 0], normal: [0, -1, 0] }
      - { id: table_left, kind: plane, point: [0, 0, 0], normal: [-1, 0, 0] }
constraints:
  - { relation: coincident, mobile: tray_bottom, fixed: table_top, sense: opposed }
  - { relation: distance, mobile: tray_front, fixed: table_front, value: 0.1, sense: aligned, side: negative }
  - { relation: distance, mobile: tray_corner, fixed: table_left, value: 0.05, side: negative }
  - { relation: coincident, mobile: cup_bottom, fixed: tray_top, sense: opposed }
  - { relation: coincident, mobile: cup_centre, fixed: tray_spot }
references:
  cup: { position: [1.35, 0.25, 0.77], orientation: [0, 0, 0, 1] }
