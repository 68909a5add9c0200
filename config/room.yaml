# The IAS-Lab room of the original Gazebo world (facts/world.md §1-2), map frame = MuJoCo world
# frame (origin at the robot's start, x east, y north). The walls are all the map server knows;
# the furniture's sizes live here, its positions in the scenario files. Units: m.
wall_thickness: 0.15
wall_height: 1.2
walls:  # centre-lines [x1, y1, x2, y2]
  start_room_west:        [-0.80, -1.88, -0.80, 1.68]
  start_room_north:       [-0.80, 1.68, 0.79, 1.68]
  start_room_south:       [-0.80, -1.88, 0.82, -1.88]
  start_room_east_upper:  [0.79, 0.52, 0.79, 1.68]
  start_room_east_lower:  [0.82, -1.88, 0.82, -0.55]
  corridor_south:         [0.74, -0.60, 6.38, -0.60]
  corridor_north:         [0.71, 0.62, 5.64, 0.62]
  corridor_mouth:         [5.64, 0.62, 5.91, 1.38]
  big_room_west:          [6.34, -4.91, 6.34, -0.52]
  big_room_south:         [6.31, -4.92, 14.06, -4.92]
  big_room_east:          [13.99, -5.00, 13.99, 0.25]
  big_room_north:         [5.91, 1.38, 10.16, 1.38]
  alcove_west:            [10.08, 1.38, 10.08, 2.18]
  alcove_north:           [10.08, 2.18, 13.50, 2.18]
  alcove_east:            [13.50, 2.18, 13.50, 0.25]
  alcove_south:           [13.50, 0.25, 13.99, 0.25]
  divider:                [9.69, -3.50, 9.69, 0.00]

pick_table:
  yaw: 0.0  # deg in the map: its sides run along x and y (the scenarios' object placement too)
  top_size: [0.913, 0.913, 0.04]
  top_surface_z: 0.775
  column_size: [0.042, 0.042]
  foot_size: [0.56, 0.56, 0.04]
delivery_table:
  radius: 0.21
  height: 0.69
cone:
  radius: 0.183
  height: 1.46

# Where randomized scenes may put the delivery tables: the delivery half of the big room.
delivery_area:
  x: [9.69, 13.99]
  y: [-4.92, 1.38]
