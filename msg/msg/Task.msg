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
# Several mobile objects (empty: one, named by mobile_object): their ids.
# Each of mobile_elements then names its object in object_id, and a
# constraint's fixed_element may be an element of another mobile object,
# which is then positioned first (the order comes from these dependencies).
# Solve only; set_task guides one object.
string[] mobile_objects
# Reference poses of the mobile objects, one per mobile_objects entry (or
# none).
geometry_msgs/Pose[] mobile_references
