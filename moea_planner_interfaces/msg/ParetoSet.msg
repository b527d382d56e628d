# The mutually non-dominated paths found by one planning run (Xue & Sun 2018).

# Stamp of the run's completion; frame_id = the planner's frame_id parameter.
std_msgs/Header header

# Sorted by increasing length (ties: safety, then smoothness).
ParetoPath[] paths

# Index into paths of the paper's best compromise (§5: the smallest distance to the ideal
# point after normalising each objective to [0, 1] over the run's whole set). If max_paths
# left that path out (possible only when a preference other than "knee" picked another
# path and max_paths < 5), the returned path nearest the ideal point by that same measure.
uint32 best_index

# Index into paths of the path the preference picked (the request's preference, else the
# planner's selection parameter; "knee" = best_index). This is the path the planner
# publishes on `plan` and ~/get_plan returns; ~/select changes it without replanning.
uint32 selected_index

# The preference that picked selected_index, as written (e.g. "knee", "safest",
# "min-clearance:0.5"); see the planner's README for the grammar.
string preference

# Indices into paths of the route alternatives, best first: the best compromise of each
# route (normalised over the whole set, so routes compare), at most the planner's
# alternatives parameter of them. Routes whose best path max_paths left out are not listed.
uint32[] alternatives

# Generations completed by the evolutionary algorithm.
uint32 generations

# Wall time of the whole run (initial population included).
builtin_interfaces/Duration planning_time
