# The default scene with a third cone where the robot would stand to pick the red cube from
# the table's north side (it must pick it from the west side instead). Map frame, m and deg.
# Only the simulator, the map server (walls, from room.yaml) and the tests' ground truth read
# this; the routine finds everything with its sensors.
name: blocked_pick
robot: {x: 0.0, y: 0.0, yaw_deg: 0.0}
pick_table: {x: 7.825, y: -2.983}
cones:
  - {x: 7.38, y: -0.77}
  - {x: 11.83, y: -3.07}
  - {x: 7.25, y: -1.75}  # on the red cube's north pick-up poses (x 7.42-7.62, y -2.0)
delivery_tables:
  - {colour: red, x: 10.587, y: -0.354}
  - {colour: green, x: 11.587, y: -0.354}
  - {colour: blue, x: 12.587, y: -0.354}
objects:  # by tag id (config/objects.yaml); yaw about the vertical
  - {id: 1, x: 8.10, y: -2.65, yaw_deg: 0.0}
  - {id: 2, x: 7.77, y: -3.34, yaw_deg: 0.0}
  - {id: 3, x: 7.52, y: -2.66, yaw_deg: 0.0}
  - {id: 4, x: 7.71, y: -2.65, yaw_deg: 0.0}
  - {id: 5, x: 7.99, y: -3.30, yaw_deg: 0.0}
  - {id: 6, x: 7.63, y: -3.18, yaw_deg: 0.0}
  - {id: 7, x: 7.90, y: -2.65, yaw_deg: 0.0}
human: {seed: null, order: null}
sensors:
  laser_noise_stddev: 0.01  # m
  camera: true
odometry:  # multiplicative drift of the integrated odometry
  linear_scale_error: 0.005   # fraction of the distance travelled
  angular_scale_error: 0.005  # fraction of the angle turned
