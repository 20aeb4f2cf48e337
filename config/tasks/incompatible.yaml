name: incompatible
description: >-
  Two point–point coincidences between segments of different lengths:
  |PmQm| = 0.1 m but |AB| = 0.2 m. No pose exists; the solver names both.
mobile:
  name: bar
  elements:
    - { id: p, kind: point, point: [0, 0, 0] }
    - { id: q, kind: point, point: [0.1, 0, 0] }
fixed:
  - name: jig
    elements:
      - { id: a, kind: point, point: [0, 0, 0] }
      - { id: b, kind: point, point: [0.2, 0, 0] }
constraints:
  - { relation: coincident, mobile: p, fixed: a }
  - { relation: coincident, mobile: q, fixed: b }
