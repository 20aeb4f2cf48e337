name: tetrahedron_dead_branch
description: >-
  A tetrahedron placed 3-2-1 as the oracle's practical configurations
  build it (one of their instances, seed 327): one point of the part on a
  fixed point, a second on a fixed line, a third on a fixed plane. The
  sphere about the pin meets the line twice; on one of the two branches
  the third point cannot reach the plane, and the rewritten rotational
  constraints miss each other by only 4.5 mrad. 0 DOF, 2 poses. Before
  the rewritten-miss threshold followed the task's features (issue #27),
  that dead branch went to the numeric stage's search (about 5 ms).
mobile:
  name: tetrahedron
  elements:
    - { id: apex, kind: point, point: [-0.5834051974494567, -0.1900539299092845, 0.38837196971512666] }
    - { id: edge, kind: point, point: [-0.8544799663143143, 0.23063029680195513, -0.9115194256526937] }
    - { id: face, kind: point, point: [-0.2705700542732017, 0.9666559291948702, -0.7127166584381088] }
fixed:
  - name: cell
    elements:
      - { id: seat, kind: point, point: [0.11813628270775967, -0.2847250058474988, 0.8603438443549037] }
      - { id: rail, kind: line, point: [0.17347088366031477, -0.5137079518772771, -0.5843347922130846], direction: [-0.7146670084243506, 0.6767185661467822, 0.17692667775672602] }
      - { id: wall, kind: plane, point: [-0.1859289075492112, 0.7490570204269171, -0.3591145494532616], normal: [0.1492395536262982, -0.9533390327771927, -0.26243521908629236] }
constraints:
  - { relation: coincident, mobile: apex, fixed: seat }
  - { relation: coincident, mobile: edge, fixed: rail }
  - { relation: coincident, mobile: face, fixed: wall }
