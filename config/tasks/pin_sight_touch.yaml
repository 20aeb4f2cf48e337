name: pin_sight_touch
description: >-
  A part pinned at its corner P (a fixed seat), its sight line L through a
  fixed target point S, and its top face touching a fixed probe tip T.
  0 DOF, 2 poses, complete: the pin turns the sight line's target into a
  parallelism (the sight line's point at the target is where the sphere
  about the corner of the target's distance from the seat meets the line)
  and the probe into an angle (the face's height over the corner), so the
  rules solve it in closed form (until 2026-12-24 the numeric stage found
  the poses, without proof).
  Built from the pose q = [0.102598, 0.205196, 0.307794, 0.923381],
  t = [0.4, 0.1, 0.3], which is among them.
mobile:
  name: part
  elements:
    - { id: corner, kind: point, point: [0, 0, 0] }
    - { id: sight, kind: line, point: [0.1, 0, 0], direction: [0, 1, 0.2] }
    - { id: top, kind: plane, point: [0, 0, 0.05], normal: [0, 0, 1] }
fixed:
  - name: cell
    pose: { position: [0, 0, 0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: seat, kind: point, point: [0.4, 0.1, 0.3] }
      - { id: target, kind: point, point: [0.408222911407, 0.275316085052, 0.341190460670] }
      - { id: probe, kind: point, point: [0.421578947368, 0.182631578947, 0.351052631579] }
constraints:
  - { relation: coincident, mobile: corner, fixed: seat }
  - { relation: coincident, mobile: sight, fixed: target }
  - { relation: coincident, mobile: top, fixed: probe }
reference: { position: [0.4, 0.1, 0.3], orientation: [0, 0, 0, 1] }
