# Node C's manipulation settings: the planning group, the planning scene, grasps, IK, OMPL and
# timing. Joint names, limits, velocities and geometry come from the robot description
# (/robot_description_mjcf); only what the description cannot say lives here. Units: m, rad, s.
group:
  name: arm_torso  # the original MoveIt group
  joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint,
           arm_6_joint, arm_7_joint]
  tool_frame: gripper_grasping_frame  # x: approach axis, y: the fingers' opening axis
  base_frame: base_footprint
  controllers:  # the controller that moves each joint (the bridge's FollowJointTrajectory servers)
    torso_controller: [torso_lift_joint]
    arm_controller: [arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint,
                     arm_6_joint, arm_7_joint]
  limit_margin: 0.02  # plans keep this far inside the joints' limits

gripper:
  controller: gripper_controller
  joints: [gripper_right_finger_joint, gripper_left_finger_joint]
  open: 0.044  # per finger (robot.md §8)
  closed: 0.0
  # A grasp holds when the fingers stall this close to half the object's width.
  width_tolerance: 0.006
  attach_link: arm_7_link  # as the original's attacher call

named_poses:  # torso, arm_1 ... arm_7 (robot.md §3)
  home: [0.15, 0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0]
  # Elbow up and folded over the table's near edge: the one stop between home and the safe
  # poses (their straight line goes through the table at every pick pose). Found by sampling
  # 3000 stops against the blocked plans of 4 picks (default scene, seed 3): the first freed
  # 8 of 9 (5.5 s each, RRTConnect's 4.8-7.8 s), the second the ninth (the triangle held).
  over_the_table: [0.285, 0.02, 1.06, -0.547, 2.148, -1.272, 1.39, 0.997]
  over_the_table_low: [0.284, 0.02, 1.06, -1.202, 2.087, -1.709, 1.39, 1.544]
# A plan whose straight line is blocked first tries these as its one stop, then OMPL.
via_poses: [over_the_table, over_the_table_low]

# The safe poses of the original, as tool poses in base_footprint (the tool pointing down):
# above the pick-up table's near edge, and above a delivery table.
safe_pick: [0.45, 0.0, 1.0]
safe_place: [0.40, 0.0, 0.95]

scene:
  padding: 0.01  # collision objects are this much larger than the objects
  table_thickness: 0.06  # the pick-up table's top as a slab this thick (the arm passes beneath)
  # The table top is known to extend at least this far beyond the outermost detections.
  table_margin: 0.3
  delivery_padding: 0.03
  # m: the range band in front where the laser scan is searched for the tables (the pick-up
  # table's column, a delivery table)
  laser_search: [0.3, 1.5]
  # Everything else the laser sees this near (m) joins the scene as columns this far apart
  # along the scan, each as wide in radius and this tall (the cones are 1.46 m, walls 1.2 m)
  laser_reach: 1.3
  laser_spacing: 0.05
  laser_height: 1.5
  # What the depth camera leaves possibly occupied on the pick-up table (a body whose tag was
  # not seen, a column whose foot is out of view; operations.table_occupancy) joins a pick's
  # scene as boxes standing on the top: columns this wide (m), in layers this high (m) from
  # the band's lower end above the top up to the tallest object. Points within the band (m
  # above the top) are grouped into bodies on a grid this fine (m); a body with a point this
  # near a detection's shape (m) is that detection; what lies this near the base (m: the
  # robot's own reach at home) or this near (m) the robot's own links (an arm stopped over the
  # table) is the robot. Every depth_stride-th pixel. A frame with the head at the target,
  # then at each of depth_views ((x, y) in base_footprint at the top's height): the near edge
  # on the arm's side, out of a view of the target, where the arm swings over the table
  # (without it the arm goes round the unseen columns there).
  depth_band: [0.015, 0.4]
  depth_cell: 0.03
  depth_layer: 0.02
  depth_self_radius: 0.4
  depth_self_padding: 0.03
  depth_body_cell: 0.01
  depth_clearance: 0.01
  depth_stride: 2
  depth_views: [[0.6, -0.22]]

# After a place, with the arm home, the head looks at the place point: the object stands there
# when the depth points within this radius (m) of it are at least this many and their highest
# is its height above the top to within this (m); else the place failed (it toppled or rolled
# off after the release).
place_check:
  radius: 0.08
  min_points: 20
  height_tolerance: 0.01

grasp:
  fingertip_clearance: 0.015  # the pads' tips stop this far above the table top
  finger_clearance: 0.015  # each pad opens this far beyond the object's face before a grasp
  approach_distance: 0.10  # pre-grasp: this far back along the approach axis
  lift: 0.12  # the linear retreat lifts the object this much
  place_clearance: 0.01  # the object's bottom this far above the delivery table when released
  place_height: 0.12  # above-place: the object's bottom this far above the table
  place_yaws: 12  # orientations about the vertical tried for the place pose
  side_grasp_height: 0.5  # side grasps hold the hexagon at this fraction of its height

ik:
  seeds: 12
  position_tolerance: 0.002
  orientation_tolerance: 0.0175  # 1 degree
  max_iterations: 60

planning:
  planner: RRTConnect
  timeout: 3.0  # s per plan
  attempts: 2
  resolution: 0.02  # rad: collision checks along a motion at this joint-space step
  clearance: 0.003  # m kept from scene objects at every checked state, so none is touched between them
  cartesian_step: 0.005  # m between IK points of a straight line
  cartesian_max_jump: 0.2  # rad: a larger joint step between IK points breaks the line
  cartesian_min_fraction: 0.95

timing:
  # Faster was measured worse: scale 1.0 with 3.0 rad/s² had 26 of 30 picks and 7 contacts in
  # bench_manipulation (the simulated servos lag the path, which then brushes the neighbours).
  # Of each joint's velocity limit. The torso (kp 30000, 2000 N: it tracks) at its full
  # 0.07 m/s: at 0.6 it bounded every motion that lifts or lowers it (home <-> safe 5.5 s).
  velocity_scale: {revolute: 0.6, prismatic: 1.0}
  acceleration: {revolute: 1.5, prismatic: 0.1}  # rad/s², m/s²
  # The planned moves (to the safe poses, home, and above the object or the delivery table: the
  # Cartesian lines after them are the slow, precise part): 0.8 and 2.5 for every motion had
  # 30/30 picks with no contact but 29/30 places (bench_manipulation --seeds 10: a hexagon
  # toppled; the arm lags a faster path more). The moves above at these too: 30/30 both, no
  # contact, arm 15.6 -> 15.0 s a pick, 10.5 -> 10.1 a place (session 18).
  transit:
    velocity_scale: {revolute: 0.8, prismatic: 1.0}
    acceleration: {revolute: 2.5, prismatic: 0.1}
  sample_period: 0.05
  goal_time_margin: 2.0  # s beyond the trajectory's end before the execution is judged
  joint_tolerance: 0.03  # rad or m: the arm "got there" when every joint is this close
