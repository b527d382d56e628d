# One collision-free path of a Pareto set and its three objective values.

# The path from start to goal (both included), in the planner's frame_id.
nav_msgs/Path path

# Objective 1: total length of the polyline, metres.
float64 length
# Objective 2: negated minimum clearance to any obstacle or the workspace border, metres
# (more negative = safer).
float64 safety
# Objective 3: mean turning angle at the interior vertices, radians (0 = straight line).
float64 smoothness
