name: edge_face_axis_twelve_poses
description: >-
  A part with an edge in a fixed face, a point on a second face, its own
  face at 0.275 m from a fixed point and an axis through another: 6
  equations, 12 poses. The edge in the face leaves a cone of rotations
  (two parameters), and no rule eliminates the rest, so the certified
  search covers the cone and proves the 12 are all (issue #27: the
  random set of 2-6 with seed 2872, one of the slowest complete ones).
mobile:
  name: part
  elements:
    - { id: edge, kind: line, point: [-0.6008124920252196, 0.14214352349179427, 0.6688917197937077], direction: [0.07250778039295001, 0.9903636425020619, 0.11799354809707187] }
    - { id: corner, kind: point, point: [0.02715164791121083, -0.42398520182493993, 0.09912992919865804] }
    - { id: face, kind: plane, point: [0.3544567109961472, -0.974703849035468, 0.03499221890999138], normal: [-0.333058774857769, -0.7408420449387418, 0.5832880222850674] }
    - { id: axis, kind: line, point: [0.4276998177171052, -0.6847226895563305, -0.7506258444295049], direction: [-0.832145439286115, -0.15299338617564895, 0.5330356382661741] }
fixed:
  - name: cell
    elements:
      - { id: table, kind: plane, point: [0.0014243208604138857, -1.4539892239385832, 0.21706115296613704], normal: [-0.8209438151402352, 0.12389493237272013, 0.5574058648017209] }
      - { id: wall, kind: plane, point: [-0.8634707543348686, -1.1700540315964474, -0.2420755457952547], normal: [-0.5163847364337993, -0.8524432988686131, -0.08177546204205571] }
      - { id: gauge, kind: point, point: [0.49594362134896475, -0.818592886268239, -0.9128127279737428] }
      - { id: pin, kind: point, point: [-1.6655746215120713, -1.1004084936568308, -0.22322140482908628] }
constraints:
  - { relation: coincident, mobile: edge, fixed: table }
  - { relation: coincident, mobile: corner, fixed: wall }
  - { relation: distance, mobile: face, fixed: gauge, value: 0.2748062817176523 }
  - { relation: coincident, mobile: axis, fixed: pin }
reference: { position: [-0.7620369487826526, -0.9659990280382478, 0.1299461536092541], orientation: [0.4361618033817664, 0.7367133203178644, 0.22485636661401937, 0.4652482985784415] }
