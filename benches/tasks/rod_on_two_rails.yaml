name: rod_on_two_rails
description: >-
  A rod 0.4 m long whose two ends slide on two skew rails (a point on a
  line, twice). The rails' common normal fixes the rod's angle to it, and
  then its far end on a plane through its rail: 2 DOF, in closed form
  and complete (issue #27; the numeric stage's local charts before).
  Built from the pose q = [0.1, 0.2, -0.15, 0.963068], t = [0.5, 0.1, 0.3].
mobile:
  name: rod
  elements:
    - { id: near_end, kind: point, point: [0, 0, 0] }
    - { id: far_end, kind: point, point: [0.4, 0, 0] }
fixed:
  - name: cell
    elements:
      - { id: rail_a, kind: line, point: [0.5, 0.1, 0.3], direction: [1, 0.2, 0] }
      - { id: rail_b, kind: line, point: [0.8500000000000001, 0.000431838294450676, 0.1339091177259342], direction: [0, 0.3, 1] }
constraints:
  - { relation: coincident, mobile: near_end, fixed: rail_a }
  - { relation: coincident, mobile: far_end, fixed: rail_b }
reference: { position: [0.5, 0.1, 0.3], orientation: [0.1, 0.2, -0.15, 0.9630680142129111] }
