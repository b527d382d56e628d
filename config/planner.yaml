# planner_node parameters: the paper's defaults (Xue & Sun 2018, §4.8), except safety_measure.
#   ros2 run moea_planner planner_node --ros-args --params-file config/planner.yaml
# Doubles are written with a decimal point (rclpy rejects an integer for a double parameter).
planner:
  ros__parameters:
    # MOEA (paper §4.1, §4.8)
    population_size: 80          # NP
    generations: 100
    repository_size: 300         # capacity of the non-dominated repository REP
    grid_divisions: 12           # adaptive-grid divisions per objective
    operators:                   # probability of each refiner operator per individual
      safety: 0.5
      shortest: 0.1
      mutation: 0.5
      smoothness: 0.5
      shortness: 0.5
      position_update: 0.5
    velocity_fraction: 0.01      # position-update bound, fraction of the workspace extent
    safety_grid: 400             # safety operator grid cells per axis
    random_rotation_points: [1, 3]
    max_shrink_steps: 20
    seed_safest_path: true
    seed_shortest_path: true
    safest_seed: widest          # grid (the paper's) | widest (beyond the paper, better clearance)
    safety_bottleneck_only: false   # beyond the paper; false = paper behaviour
    # Safety measure (beyond the paper): corridor = the least clearance outside the zones of
    # radius endpoint_zone round start and goal (robots start and stop near walls: on real
    # maps the paper's measure ties every path at the endpoints' clearance); path = eq. 3.
    safety_measure: corridor     # corridor | path
    endpoint_zone: 1.0           # metres, >= 0; at most a quarter of the start-goal distance is used
    route_seeds: 2               # beyond the paper: shortest paths of other routes seeded, 0..20
    max_planning_time: 0.0       # seconds, 0 = unlimited
    seed: -1                     # -1 = fresh entropy every plan
    # Map and frames
    robot_radius: 0.0            # metres
    frame_id: map                # read-only after start-up
    occupied_threshold: 65       # OccupancyGrid cells >= this are obstacles
    unknown_is_obstacle: true
    workspace: [0.0, 0.0, 0.0, 0.0]   # [xmin, ymin, xmax, ymax] for polygon-only maps; zeros = unset
    # Behaviour and display
    plan_on_goal: true
    marker_colour_by: length     # length | safety | smoothness
    feedback_period: 0.1         # seconds between ~/compute_pareto_set feedback messages
    # Choosing from the set: the path published on plan (goal_pose plans, requests with an
    # empty preference): knee | shortest | safest | smoothest | weights:a,b,c |
    # min-clearance:X | max-length:X (X in metres); route alternatives a ParetoSet lists.
    selection: knee
    alternatives: 3
    replan_on_change: true       # replan the standing goal_pose goal when the map changes
    # Lifecycle: true = configure and activate at start-up; false = wait for lifecycle_manager
    autostart: true
