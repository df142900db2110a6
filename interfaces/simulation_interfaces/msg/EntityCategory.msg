# The broad kind of an entity.

uint8 CATEGORY_OBJECT = 0          # anything else, or not said
uint8 CATEGORY_ROBOT = 1           # robots of all kinds, usually with ROS 2 interfaces
uint8 CATEGORY_HUMAN = 2           # simulated people (treated specially for safety)
uint8 CATEGORY_DYNAMIC_OBJECT = 4  # things that move: vehicles, animals, obstacles
uint8 CATEGORY_STATIC_OBJECT = 5   # things that stay put unless moved with SetEntityState

uint8 category
