# One node of a multi-object solve's tree of choices: a solution of one
# mobile object, solved with the objects before it placed as the choices on
# the path to it (each at its solution's representative pose).
# Index of the choice this one was solved under (-1: the first object's).
int32 parent
string object
# The solution's index among its object's solutions under that parent.
uint32 index
pmf_msgs/Solution solution
