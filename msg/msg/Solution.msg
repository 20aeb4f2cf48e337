# One solution: a pose (dof = 0) or a subspace of poses of the mobile frame.
uint8 WELL_CONSTRAINED=0
uint8 UNDER_CONSTRAINED=1
uint8 REDUNDANT=2
uint8 INCOMPATIBLE=3
uint8 NOT_DECOUPLED=4

uint8 status
uint32 dof
# Representative pose (nearest to the reference, if one was given).
geometry_msgs/Pose pose
# Readable descriptions of the rotational and translational parts.
string rotation
string translation
# Kind of translational locus: free, plane, line, point, sphere, cylinder, circle, ellipse, curve
# (a loop where a cylinder meets a sphere or a second cylinder).
string locus
# How it was found: "symbolic" (rewriting rules and closed forms) or
# "numeric" (the numeric stage: the certified search along a rotational
# family, a descent on the equations, or a subspace described in a local
# chart whose parameters are n1..n6).
string method
pmf_msgs/FreeParameter[] parameters
float64[] representative_parameters
# Largest input-constraint residual at the representative (m or rad).
float64 residual
# Indices of input constraints found redundant.
uint32[] redundant
# Poses spread over the subspace, when the Solve request asked for samples
# (a single pose gives itself once); empty otherwise.
geometry_msgs/Pose[] samples
