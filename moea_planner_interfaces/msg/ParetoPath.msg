# One collision-free path of a Pareto set and its three objective values.

# The path from start to goal (both included), in the planner's frame_id.
nav_msgs/Path path

# Objective 1: total length of the polyline, metres.
float64 length
# Objective 2: negated minimum clearance to any obstacle or the workspace border, metres
# (more negative = safer). With the planner's safety_measure parameter "corridor" (its
# default) the minimum leaves out the zones of radius endpoint_zone round start and goal;
# with "path" it is taken over the whole path (the paper's eq. 3).
float64 safety
# Objective 3: mean turning angle at the interior vertices, radians (0 = straight line).
float64 smoothness

# The route (homotopy class: which side of each obstacle the path passes) of this path.
# Ids number the routes of one planning run, 0 = the route of its shortest path; paths with
# equal ids go round the obstacles the same way. Comparable only within one ParetoSet.
uint32 route
