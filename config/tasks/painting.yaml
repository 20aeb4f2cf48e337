name: painting
description: >-
  Paper section 3.2: teleoperated spray painting. The nozzle plane Πm
  (through the nozzle tip, normal along the nozzle) stays parallel to the
  wall Πf at distance p = 0.2 m, nozzle pointing at the wall:
  d(Πm, Πf) = p. Free: the two translations in the wall plane and the
  rotation about the wall normal (3 DOF).
mobile:
  name: nozzle
  elements:
    - { id: nozzle_plane, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
fixed:
  - name: wall
    pose: { position: [1.0, 0, 0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: wall_plane, kind: plane, point: [0, 0, 0], normal: [-1, 0, 0] }
constraints:
  - { relation: distance, mobile: nozzle_plane, fixed: wall_plane, value: 0.2, sense: opposed, side: positive }
reference: { position: [0.7, 0.1, 0.5], orientation: [0, 0.7071068, 0, 0.7071068] }
