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

std_msgs/Header header
uint8 state
string state_text
string task_name
uint32 branch
uint32 dof
# Distance of the master from the subspace: translation (m) and rotation (rad).
float64 distance
float64 angle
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
