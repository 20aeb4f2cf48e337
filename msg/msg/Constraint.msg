# One input constraint between a mobile and a fixed element.
uint8 COINCIDENT=0
uint8 DISTANCE=1
uint8 PARALLEL=2
uint8 PERPENDICULAR=3
uint8 ANGLE=4

uint8 SENSE_EITHER=0
uint8 SENSE_ALIGNED=1
uint8 SENSE_OPPOSED=2

uint8 SIDE_EITHER=0
uint8 SIDE_POSITIVE=1
uint8 SIDE_NEGATIVE=2

uint8 relation
string mobile_element
string fixed_element
# Distance (metres, >= 0) or angle (radians, [0, pi]) between the characteristic
# vectors (line direction, plane normal); ignored by the other relations.
float64 value
# For parallel-type relations: SENSE_EITHER branches over both senses.
uint8 sense
# For distances to planes: SIDE_EITHER branches over both sides.
uint8 side
