# Node A: the navigation tree's prefixed poses for this lab (the original's NavigationModels
# constants; map frame, m and deg) and the routine's settings. Objects and delivery tables are
# found with the sensors; only the furniture that never moves (the pick-up table, like the
# walls on the map) and the default scene's delivery tables (for extra_points_flag false, as
# the original's prefixed D poses) are written here.
crossing:
  corridor_exit: [8.4, -0.1, -90]  # *C: out of the corridor, the cone at (7.38, -0.77) behind
  # m: crossing poses are waypoints: within this of one, heading along the way on and with
  # that way clear of the table, the robot drives on to the next pose (no stop, no turn to
  # the crossing's yaw: ~2-3 s each). Passed at 0.3 m on the way south, the robot turned west
  # while the next goal was planned, cut the table's south-east corner and was blocked (20 s).
  pass_radius: 0.3
pick_table:
  centre: [7.825, -2.983]
  first_side: north  # the side seen first, on the way from the corridor
  stand_off: 0.53  # m from the table's edge to the robot's centre
  stand_off_min: 0.45  # nearer when a wall behind leaves no room
  wall_clearance: 0.45  # m from the robot's centre to a wall (navigation's lethal radius)
  crossing_offset: 0.65  # crossing poses this far beyond the table's edges
  # m: an object this far in from another edge is also picked from there when the nearest
  # edge's poses cannot be reached (Node C's IK reaches 0.25 m in at these stand-offs)
  reach_depth: 0.2
  # m: at a pick-up pose Node B looks (sweeping the head) until it has found the target and
  # the tags seen this near it; those further away join the planning scene from memory
  view_radius: 0.5
# The extra part: two spots in turn until the tables are told (the laser sees +-110 deg). The
# first faces north-east from beside the south passage round the divider, the way the robot
# comes, so the whole delivery half but its south-west corner is in view; the second, at the
# east end, looks back behind the tables the first saw in front. `bench/bench_observation.py
# --scenes 100` (the default scene and seeds 1-99 on the bridge's laser): the first look finds
# all three tables in 64, two looks in 95 (the single spot (11.0, -2.8) facing north, then
# south: 44 and 64). The spots are south of the middle:
# from the pick-up table's north side the planner (which knows only the walls) took the north
# way to (11.3, -1.9), met the row of tables and turned back (routine.test: 32 s sim; 15 s the
# south way).
observation:
  poses:
    - [11.0, -3.4, 45]
    - [12.8, -3.4, 135]
  alternatives:  # x, y: where to look from instead when a pose above cannot be reached (a
    # table on it); the yaw stays the replaced pose's, so both headings are still scanned
    - [11.3, -1.9]
    - [12.3, -1.9]
delivery:
  stand_off: 0.75  # m from the table's centre (Node C places 0.75 m ahead)
  attempts: 3  # docking poses tried, best first
  default_tables:  # extra_points_flag false: the default scene's tables
    red: [10.587, -0.354]
    green: [11.587, -0.354]
    blue: [12.587, -0.354]
# After a survey that leaves objects unseen, Node A looks at the table's top with the depth
# camera: a body with no tag seen on it tells which side to survey next (its nearest).
survey:
  band: [0.015, 0.4]  # m above the top
  body_cell: 0.01  # m: points connected on this grid are one body (objects stand >= 3 cm apart)
  min_points: 10  # a body has at least these (the triangle at 1.4 m: ~100 at stride 2)
  explained_radius: 0.03  # m: a body with a point this near a tag seen is that tag's
  stride: 2  # every 2nd depth pixel each way
  max_range: 2.5  # m
tables_detector:
  radius_tolerance: 0.02  # m
  loose_tolerance: 0.04  # m: when fewer than three are within radius_tolerance (a far table)
  merge_distance: 0.15
  sample_heights: [0.2, 0.35, 0.5]
  patch_half: 6
  min_saturation: 90
  min_value: 40
  min_fraction: 0.5
  looks: 2
  max_bearing: 1.1  # rad: tables further round are faced by turning the base
  aim_tolerance: 0.17  # rad (10 deg) the head may aim off a table: it need only be in view
recovery:
  pick_attempts: 2  # Node B + Node C again after a failed pick
  human_attempts: 3  # asks for a valid order
timeouts:  # wall s
  start: 60.0  # for each service and action server at start
  human: 10.0  # for each answer of the human node
  navigation: 400.0
  manipulation: 300.0
  detection: 120.0
  plan: 5.0  # move_base's make_plan (and for the service, when asked)
