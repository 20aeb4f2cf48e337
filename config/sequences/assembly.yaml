name: assembly
description: >-
  Paper section 3.1: the cover slides onto the base through configurations
  (a) to (d), each a well-constrained task over the same cover and base.
  Each step completes once the operator has held the cover within 2 mm and
  0.02 rad of the step's pose for half a second.
steps:
  - { task_file: ../tasks/assembly_a.yaml, advance: dwell, tolerance_m: 0.002, tolerance_rad: 0.02, dwell_s: 0.5 }
  - { task_file: ../tasks/assembly_b.yaml, advance: dwell, tolerance_m: 0.002, tolerance_rad: 0.02, dwell_s: 0.5 }
  - { task_file: ../tasks/assembly_c.yaml, advance: dwell, tolerance_m: 0.002, tolerance_rad: 0.02, dwell_s: 0.5 }
  - { task_file: ../tasks/assembly_d.yaml, advance: dwell, tolerance_m: 0.002, tolerance_rad: 0.02, dwell_s: 0.5 }
