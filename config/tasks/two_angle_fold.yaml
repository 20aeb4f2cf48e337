name: two_angle_fold
description: >-
  Two angles and nothing else: a line of the mobile object at 0.4 rad from
  the floor's normal and a plane of it at 0.2 rad from a wall's normal. The
  rotation is a 1-DOF two-angle family valid on two intervals of its
  parameter (each end a fold where its two branches meet), the translation
  free (4 DOF). A master turning about the vertical drives the nearest
  rotation into the folds, where it leaps: the demo of the slave-safe
  target stream (README "Slave-safe targets").
mobile:
  name: m
  elements:
    - { id: l, kind: line, point: [0, 0, 0], direction: [1, 0, 0] }
    - { id: q, kind: plane, point: [0, 0, 0], normal: [0, 1, 0] }
fixed:
  - name: f
    elements:
      - { id: n, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: w, kind: plane, point: [0, 0, 0], normal: [1, 0, 0] }
constraints:
  - { relation: angle, mobile: l, fixed: n, value: 0.4 }
  - { relation: angle, mobile: q, fixed: w, value: 0.2 }
