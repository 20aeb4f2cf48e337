name: tetrahedron_321
description: >-
  The 3-2-1 locating principle with point contacts: the part's corner P
  sits in a conical seat (a fixed point), a second point Q rides on a
  V-groove (a fixed line), a third point R rests on a pad (a fixed plane).
  0 DOF: sequential pinning pins P, then Q on the sphere about P meets the
  groove twice, then R on the circle about PQ meets the pad twice: up to
  four poses (two for this fixture).
mobile:
  name: part
  elements:
    - { id: corner, kind: point, point: [0, 0, 0] }        # P
    - { id: groove_pin, kind: point, point: [0.1, 0, 0] }  # Q
    - { id: pad_pin, kind: point, point: [0, 0.08, 0] }    # R
fixed:
  - name: fixture
    pose: { position: [0.5, 0.2, 0.0], orientation: [0, 0, 0, 1] }
    elements:
      - { id: seat, kind: point, point: [0, 0, 0] }
      - { id: groove, kind: line, point: [0.1, -0.1, -0.1], direction: [0, 1, 1] }
      - { id: pad, kind: plane, point: [0, 0.08, 0], normal: [0.3, 0.5, 0.8] }
constraints:
  - { relation: coincident, mobile: corner, fixed: seat }
  - { relation: coincident, mobile: groove_pin, fixed: groove }
  - { relation: coincident, mobile: pad_pin, fixed: pad }
reference: { position: [0.5, 0.2, 0.0], orientation: [0, 0, 0, 1] }
