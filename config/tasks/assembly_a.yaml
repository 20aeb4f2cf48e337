name: assembly_a
description: >-
  Paper section 3.1, configuration (a): cover on base.
  Σm = Σf, d(Pm, Πf) = dv = 0.05 m, d(Pm, Υf) = p + dh = 0.01 + 0.04 m,
  ∡(Πm, Πf) = α = 0.35 rad. Base box x ∈ [0, 0.4], y ∈ [0, 0.3], z ∈ [0, 0.1]
  in its own frame; the cover's frame is at its front-bottom-left corner Pm.
mobile:
  name: cover
  elements:
    - { id: cover_bottom, kind: plane, point: [0, 0, 0], normal: [0, 0, -1] }   # Σm
    - { id: cover_front, kind: plane, point: [0, 0, 0], normal: [1, 0, 0] }     # Πm
    - { id: cover_corner, kind: point, point: [0, 0, 0] }                      # Pm
fixed:
  - name: base
    pose: { position: [0.5, -0.15, 0.7], orientation: [0, 0, 0, 1] }
    elements:
      - { id: base_top, kind: plane, point: [0, 0, 0.1], normal: [0, 0, 1] }     # Σf
      - { id: base_front, kind: plane, point: [0.4, 0, 0], normal: [1, 0, 0] }   # Πf
      - { id: base_rail, kind: plane, point: [0, 0, 0], normal: [0, 1, 0] }      # Υf
constraints:
  - { relation: coincident, mobile: cover_bottom, fixed: base_top, sense: opposed }
  - { relation: distance, mobile: cover_corner, fixed: base_front, value: 0.05, side: positive }
  - { relation: distance, mobile: cover_corner, fixed: base_rail, value: 0.05, side: positive }
  - { relation: angle, mobile: cover_front, fixed: base_front, value: 0.35 }
reference: { position: [0.9, -0.1, 0.8], orientation: [0, 0, 0.1736482, 0.9848078] }
