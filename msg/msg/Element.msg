# A point, line or plane of an object, in that object's frame (metres).
uint8 POINT=0
uint8 LINE=1
uint8 PLANE=2

# Unique id across the task.
string id
# Id of the fixed object it belongs to (ignored for mobile elements).
string object_id
# POINT, LINE or PLANE.
uint8 kind
# The point; a point on the line; a point on the plane (metres).
geometry_msgs/Point position
# Line direction or plane normal (non-zero, need not be unit); ignored for points.
geometry_msgs/Vector3 direction
