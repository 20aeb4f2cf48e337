# One step of a task sequence: a task over the sequence's mobile object and
# how the step completes.
uint8 ADVANCE_DWELL=0
uint8 ADVANCE_MANUAL=1

pmf_msgs/Task task
# DWELL: once the operator's commanded pose has stayed within tolerance_m
# and tolerance_rad of the step's subspace for dwell_s. MANUAL: on a call
# of the node's next_step service.
uint8 advance
# m, rad, s.
float64 tolerance_m
float64 tolerance_rad
float64 dwell_s
