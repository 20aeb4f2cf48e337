# Status of the guidance loop, published at a low rate.
uint8 IDLE=0
uint8 GUIDING=1
uint8 STALE_INPUT=2
uint8 DISABLED=3
uint8 INCOMPATIBLE=4
# The clutch is released (operator not present): zero wrench, target held.
uint8 CLUTCH_RELEASED=5
# The clutch is engaged again; waiting for the master's orientation to come
# within alignment_gate_rad of the held target's.
uint8 ALIGNING=6
# A new subspace (task, branch, re-solve) within join_distance_m and
# join_angle_rad of the target: the target moves to it within the motion
# limits (off it until it arrives), the wrench pulling.
uint8 JOINING=7
# A new subspace farther than that: the target stops within the limits, the
# wrench ramps out; it joins once the operator re-engages (clutch released
# and engaged, or guidance disabled and enabled). lag_* give how far it is.
uint8 DISCONNECTED=8

std_msgs/Header header
uint8 state
string state_text
string task_name
uint32 branch
uint32 dof
# Distance of the master from the subspace: translation (m) and rotation (rad).
float64 distance
float64 angle
# Lag of the published target behind the projected one (it moves within the
# target_max_* limits): translation (m) and rotation (rad); when
# DISCONNECTED, its distance to the new subspace.
float64 lag_distance
float64 lag_angle
# Loop period (s): mean and max since the last status; p50 and p99 since start.
float64 period_mean
float64 period_max
float64 period_p50
float64 period_p99
uint64 overruns
uint64 ticks
uint64 dropped_inputs
# Passivity: energy left in the fixture's tank (J), and the stiffness cap
# from the declared device damping (N/m; inf when none is declared).
float64 tank_energy
float64 stiffness_limit
# Fixed objects mapped to TF frames (parameter fixed_object_frames) whose
# pose cannot be found: an unknown frame, or a chain that does not connect
# to frame_id; one sentence each, naming the object and the frame. Empty
# when every mapped object of the active task is placed from TF.
string[] tf_problems
# The projected target's free parameters on the active solution (the knobs:
# names as in Solution.parameters, values in their units; empty without a
# subspace or before the first master sample).
string[] parameter_names
float64[] parameters
