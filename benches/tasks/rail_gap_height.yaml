name: rail_gap_height
description: >-
  A carriage on a rail with a face kept at a gap from a bar and a rod at a
  height over a table (senses open): the face parallel to the bar and the
  rod parallel to the table leave a two-angle family of rotations, and the
  pin on the rail with the two distances leaves one condition on it, so the
  certified search over the family's cone finds 16 isolated poses over
  four branches and both signs (8 searches). Random geometry (the oracle's
  set of seed 1546 of three constraints), made from one of the poses.
mobile:
  name: carriage
  elements:
    - { id: pin, kind: point, point: [-0.21633392573123977, 0.7171976926044041, 0.9568895641604889] }
    - { id: face, kind: plane, point: [-0.009020395325073594, -0.3980044794177, -0.34424782458409986], normal: [-0.0954321164850667, 0.8420530470096751, 0.5308854652040332] }
    - { id: rod, kind: line, point: [0.3633586419434165, 0.22312616499692295, -0.9828366630682801], direction: [0.7819410041382945, -0.5851665776586629, 0.21482165262944056] }
fixed:
  - name: cell
    elements:
      - { id: rail, kind: line, point: [-0.11556952440757406, 0.41846231698200587, 0.24803983991932954], direction: [-0.17387671427866724, 0.5967812212080369, -0.7833384085087994] }
      - { id: bar, kind: line, point: [0.8874014422282794, -0.6491972991905213, -0.21834770718041518], direction: [0.5897027051419752, 0.6041135248331336, -0.5360014633020357] }
      - { id: table, kind: plane, point: [-0.3684199038664029, 0.8003021674181809, 0.5766058810019494], normal: [0.9138231129080865, -0.4056040717456766, 0.020313918831743577] }
constraints:
  - { relation: coincident, mobile: pin, fixed: rail }
  - { relation: distance, mobile: face, fixed: bar, value: 0.7386860001748285 }
  - { relation: distance, mobile: rod, fixed: table, value: 1.5674970837981903 }
