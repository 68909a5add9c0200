# The objects and obstacles on the pick-up table (facts/world.md §3): the one source of their
# ids, names, colours, shapes and AprilTags, read by the simulator, the perception and the
# manipulation alike. Units: m, kg.
tag_family: tag36h11
# The black square of a printed tag covers this fraction of the tag plate's edge (white margin).
tag_black_fraction: 0.8
# Thickness of the printed tag plate on the object's face (the tag frame is on its surface).
tag_plate_thickness: 0.001

objects:
  - id: 1
    name: blue_hexagon
    role: object          # object = to be picked and delivered; obstacle = to be avoided
    colour: blue
    shape: hexagonal_prism
    circumradius: 0.025
    height: 0.10
    mass: 0.7
    tag_size: 0.026       # edge of the black square
    tag_face: top
  - id: 2
    name: green_triangle
    role: object
    colour: green
    shape: triangular_prism
    base: 0.065           # width of the base, across the two 45-degree flanks
    height: 0.0325        # apex above the base
    length: 0.05          # extrusion length
    mass: 0.7
    tag_size: 0.026
    tag_face: slope       # on one 45-degree flank
  - id: 3
    name: red_cube
    role: object
    colour: red
    shape: box
    size: [0.05, 0.05, 0.05]
    mass: 0.7
    tag_size: 0.026
    tag_face: top
  - {id: 4, name: gold_obstacle_4, role: obstacle, colour: gold, shape: hexagonal_prism,
     circumradius: 0.05, height: 0.20, mass: 2.0, tag_size: 0.052, tag_face: top}
  - {id: 5, name: gold_obstacle_5, role: obstacle, colour: gold, shape: hexagonal_prism,
     circumradius: 0.05, height: 0.20, mass: 2.0, tag_size: 0.052, tag_face: top}
  - {id: 6, name: gold_obstacle_6, role: obstacle, colour: gold, shape: hexagonal_prism,
     circumradius: 0.05, height: 0.20, mass: 2.0, tag_size: 0.052, tag_face: top}
  - {id: 7, name: gold_obstacle_7, role: obstacle, colour: gold, shape: hexagonal_prism,
     circumradius: 0.05, height: 0.20, mass: 2.0, tag_size: 0.052, tag_face: top}
