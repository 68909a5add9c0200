"""Names and bit masks shared by the world and robot builders (one place for magic values)."""

ROBOT_NAME = "tiago"  # model name of the robot in the ground-truth services

# Contact filtering: a pair collides when (contype1 & conaffinity2) or (contype2 & conaffinity1).
CONTACT_FLOOR = 1  # the floor touches objects only (the base is carried by its planar joints)
CONTACT_STATIC = 2  # walls, tables, cones
CONTACT_ROBOT = 4
CONTACT_OBJECT = 8
CONTACT_FLOOR_AFFINITY = 0
CONTACT_STATIC_AFFINITY = 0
CONTACT_ROBOT_AFFINITY = CONTACT_STATIC | CONTACT_ROBOT | CONTACT_OBJECT
CONTACT_OBJECT_AFFINITY = CONTACT_FLOOR | CONTACT_STATIC | CONTACT_ROBOT | CONTACT_OBJECT

# Geom groups: what the laser sees (world) and what it must not (the robot itself, tags).
COLLISION_GROUP = 0  # robot collision primitives (also drawn)
WORLD_GROUP = 1  # walls, furniture, objects: seen by the laser
VISUAL_GROUP_ROBOT = 2  # robot visual-only parts (wheels, casters, camera body)
TAG_GROUP = 2  # AprilTag plates (visual only; groups above 2 are hidden by default)
LASER_GEOM_GROUPS = (0, 1, 0, 0, 0, 0)  # mj_multiRay geomgroup filter: the world only
