# A volume: empty (unbounded), a box, a convex hull or a sphere. Relative to an entity's
# canonical link where it belongs to an entity (REP-103).

uint8 TYPE_EMPTY = 0        # no points: unbounded
uint8 TYPE_BOX = 1          # two points: opposite corners of an axis-aligned box
uint8 TYPE_CONVEX_HULL = 2  # three or more points, not all on one line
uint8 TYPE_SPHERE = 3       # two points: the centre, then the radius in the second's x

uint8 type
geometry_msgs/Vector3[] points   # as the type says
