# A free parameter of a solution subspace.
string name
# "rad" or "m".
string unit
# Valid ranges: [lower[i], upper[i]]; unbounded ends are +-inf.
float64[] lower
float64[] upper
