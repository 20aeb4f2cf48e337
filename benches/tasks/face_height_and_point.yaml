name: face_height_and_point
description: >-
  A gauge face held 0.2 m above a surface plate and 0.8 m from a marked
  point 1 m above it (distances, senses open): four branches by the
  face's normal and side, of which two hold (the face at 0.2 m, each
  normal, every turn and slide: 3 DOF) and two are dead (the point 1.2 m
  from the face at any turn). A fixed point on the turning face is a
  locus that turns with it until the face's parallelism orients it.
mobile:
  name: gauge
  elements:
    - { id: face, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
fixed:
  - name: plate
    pose: { position: [0, 0, 0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: top, kind: plane, point: [0, 0, 0], normal: [0, 0, 1] }
      - { id: mark, kind: point, point: [1, 2, 1] }
constraints:
  - { relation: distance, mobile: face, fixed: top, value: 0.2 }
  - { relation: distance, mobile: face, fixed: mark, value: 0.8 }
reference: { position: [0, 0, 0.2], orientation: [0, 0, 0, 1] }
