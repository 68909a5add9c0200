# Navigation: the map, localization, move_base (costmap, global and local planner, recoveries)
# and the original's ObstaclesDetector. Units: m, rad, s (sim).
map:
  resolution: 0.05
  # /localization_map: the same walls finer, for scan matching (at 5 cm the cells' edges put a
  # wall's surface up to 2.5 cm off, and the fit inherited that bias: 1-2.7 cm at the stops).
  localization_resolution: 0.01
  padding: 0.5  # free margin around the walls' bounding box

robot:
  radius: 0.275  # navigation footprint (facts/robot.md §4)

costmap:
  inflation_margin: 0.15  # lethal within radius + this (> the stop margin: no plan it refuses)
  # A goal (and the last 0.4 m to it) may be this near obstacles: the stop margin; a pick
  # approach between the table and a wall leaves 0.45 m each side.
  goal_margin: 0.1
  inflation_radius: 0.8  # cost decays to zero here
  cost_scale: 4.0  # path cost = length * (1 + cost_scale * cost), cost in [0, 1)
  laser_obstacle_range: 4.0  # marks from laser points nearer than this
  laser_clear_range: 5.0  # rays clear the obstacle layer up to their hit (or this)
  # s (sim) between the scans that mark the costmap while no goal drives (every scan marks
  # while one does)
  idle_scan_period: 0.5
  camera_height_band: [0.05, 1.5]  # depth points between these heights are obstacles
  camera_range: 2.5
  # every camera_stride-th pixel in each direction of the decimated depth stream (the Xtion's
  # at a quarter of its resolution each way: the bridge's ~depth_decimation)
  camera_stride: 1
  # /move_base/global_costmap/costmap (the whole map) and /move_base/local_costmap/costmap (a
  # square of 2 * local_window around the robot), published at this rate while subscribed
  publish_rate: 1.0  # Hz (sim)
  local_window: 2.5  # m

global_planner:
  tolerance: 0.2  # a goal inside cost this close to free is moved to the nearest free cell: off
  # A periodic replan replaces the plan being followed only if that one is blocked or the new
  # one is this fraction cheaper (two near-equal ways round the divider swapped every replan).
  replan_hysteresis: 0.15
  replan_period: 2.0  # s (sim) between a drive's plan refreshes

local_planner:
  max_linear: 1.0  # the controller's limit (0.8 cost 8 s a routine)
  min_linear: 0.05
  max_reverse: 0.2
  max_angular: 1.5  # of the controller's 2.09 (at 1.0 each turn to a goal's yaw took 1.5-3 s)
  linear_acceleration: 1.0
  angular_acceleration: 2.0
  lookahead: 0.6  # m along the plan
  slow_clearance: 0.5  # below this clearance (beyond the footprint) speed scales down
  # the same beside the map's walls alone, on a straight plan: the corridor at 1 m/s (0.5: 0.52)
  slow_wall_clearance: 0.2
  stop_margin: 0.1  # anything inside radius + this in the direction of travel: stop
  rate: 20.0  # Hz (sim)
  xy_tolerance: 0.02  # the estimate's; with localization error the truth stays within 5 cm
  yaw_tolerance: 0.0175  # 1 deg, the estimate's: with localization error the truth within 3
  fine_approach_distance: 0.4  # the last metres are driven slowly and straight
  # s (sim): an arrival is confirmed after the base has stood still this long (under load the
  # pose can lag the robot)
  arrival_settle: 0.3
  # tolerances times this still count for an arrival checked after the settling (the pose's
  # lag under load moved it 1-2 deg past the 1 deg tolerance: a turn back and another
  # settling); the truth stays within the navigation tests' 5 cm and 3 deg
  arrival_slack: 1.5
  # s (sim): a command ramps over the sim time since the last one, at most this (the base's
  # cmd_vel timeout): a late loop must not brake at one nominal period's ramp (a goal overrun
  # by 0.35 m), nor several commands at one instant each ramp a period (they ran ahead of the
  # base)
  max_control_period: 0.25
  fine_approach_gain: 2.0  # 1/s: at this speed per metre left (1.0 took 2.7 s for the last 0.4 m)

recovery:
  stuck_time: 4.0  # s without progress -> a recovery
  progress_distance: 0.1
  max_recoveries: 4  # then abort
  rotate_angle: 6.283
  backup_distance: 0.25
  goal_timeout: 180.0
  stall_factor: 3  # no progress for this many stuck_times (while not blocked): a recovery
  # refreshes in a row that find the goal in collision abort it, as it would have been
  # refused at the start (a delivery table beside an observation spot: the drive on to be
  # blocked there and refused by recovery 1 cost ~5 s)
  collision_replans: 2

localization:
  initial_pose: [0.0, 0.0, 0.0]  # x, y, yaw in the map
  beams: 120  # beams used per scan (evenly subsampled)
  max_range: 8.0
  sigma: 0.05  # likelihood field width
  min_inlier_fraction: 0.35  # below: "lost" (the fit is not trusted)
  inlier_distance: 0.1
  # A scan is fitted only once odometry has moved this far (m) or turned this much (rad) since
  # the last fit (amcl's update_min_d, update_min_a): standing still, nothing changes but CPU
  # time; driving at 1 m/s every 10 Hz scan is still fitted.
  update_min_d: 0.02
  update_min_a: 0.02
  transform_tolerance: 0.1  # map->odom stamped this far ahead (as amcl)

navigation_server:
  # While a goal runs the head looks this far down (head_2, rad) so that the depth layer sees
  # what stands above the laser's plane near the robot: level, the pick-up table's near edge
  # leaves the camera's view 0.94 m away; at -0.35, 0.44 m away (the tucked arm reaches 0.28).
  head_tilt_while_driving: -0.35

obstacles_detector:
  cluster_gap: 0.1  # neighbouring points further apart start a new cluster
  min_points: 5
  wall_distance: 0.12  # points this close to a mapped wall are walls
  radius_range: [0.1, 0.35]  # fitted circles outside this are not obstacles
  scans: 5  # scans averaged
  max_range: 6.0
