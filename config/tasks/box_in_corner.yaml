name: box_in_corner
description: >-
  A box pushed into a corner: three of its faces on the floor and the two
  walls, each face's sense left open as CAD exports it. 0 DOF. Of the
  eight branches of the senses, the four that mirror the box (each pair of
  normals can be turned onto its pair of faces, all three only with the
  handedness kept) are ruled out by the determinant a rotation keeps, with
  no search; the other four each place the box, three of them on the far
  side of a wall.
mobile:
  name: box
  elements:
    - { id: bottom, kind: plane, point: [0, 0, 0], normal: [0, 0, -1] }
    - { id: back, kind: plane, point: [0, 0, 0], normal: [-1, 0, 0] }
    - { id: side, kind: plane, point: [0, 0, 0], normal: [0, -1, 0] }
fixed:
  - name: room
    pose: { position: [1.0, 2.0, 0.0], orientation: [0, 0, 0.258819, 0.965926] }
    elements:
      - { id: floor, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: wall_x, kind: plane, point: [0, 0, 0], normal: [1, 0, 0] }
      - { id: wall_y, kind: plane, point: [0, 0, 0], normal: [0, 1, 0] }
constraints:
  - { relation: coincident, mobile: bottom, fixed: floor, sense: either }
  - { relation: coincident, mobile: back, fixed: wall_x, sense: either }
  - { relation: coincident, mobile: side, fixed: wall_y, sense: either }
reference: { position: [1.0, 2.0, 0.0], orientation: [0, 0, 0.258819, 0.965926] }
