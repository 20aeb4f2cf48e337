# A relational positioning task: one mobile object, fixed objects, constraints.
string name
string mobile_object
pmf_msgs/Element[] mobile_elements
pmf_msgs/FixedObject[] fixed_objects
pmf_msgs/Element[] fixed_elements
pmf_msgs/Constraint[] constraints
# Each solution's representative is its pose nearest to the reference.
bool has_reference
geometry_msgs/Pose reference
