# A fixed object: its id and the pose of its frame in the world.
string id
geometry_msgs/Pose pose
