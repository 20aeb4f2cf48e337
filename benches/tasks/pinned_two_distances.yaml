name: pinned_two_distances
description: >-
  A practical configuration whose rotation is a two-angle family: a ball
  joint (one point of the part pinned on a fixed point) and two measured
  distances from points of the part to fixed points. Each distance, with
  the pin, is an angle between a turned vector and a fixed one, so the
  rotation keeps one degree of freedom on each of the family's two
  branches, and the translation follows the pin (1 DOF, 2 subspaces).
  Made from the pose rotated 0.7 rad about (1, 2, 3), at (0.2, −0.1, 0.5).
mobile:
  name: part
  elements:
    - { id: ball, kind: point, point: [0, 0, 0] }
    - { id: a, kind: point, point: [0.4, 0.1, 0] }
    - { id: b, kind: point, point: [0, 0.3, 0.2] }
fixed:
  - name: cell
    elements:
      - { id: socket, kind: point, point: [0.2, -0.1, 0.5] }
      - { id: qa, kind: point, point: [0.9, 0.3, 0.1] }
      - { id: qb, kind: point, point: [-0.2, 0.6, 0.9] }
constraints:
  - { relation: coincident, mobile: ball, fixed: socket }
  - { relation: distance, mobile: a, fixed: qa, value: 0.543196303269 }
  - { relation: distance, mobile: b, fixed: qb, value: 0.587980145169 }
