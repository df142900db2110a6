# What a simulator implements of the standard: the values listed in `features`.

uint8 SPAWNING = 0                  # SpawnEntity
uint8 DELETING = 1                  # DeleteEntity
uint8 NAMED_POSES = 2               # GetNamedPoses
uint8 POSE_BOUNDS = 3               # GetNamedPoseBounds
uint8 ENTITY_TAGS = 4               # tags in EntityFilters (GetEntities, ...)
uint8 ENTITY_BOUNDS = 5             # GetEntityBounds
uint8 ENTITY_BOUNDS_BOX = 6         # bounds filters of TYPE_BOX
uint8 ENTITY_BOUNDS_CONVEX = 7      # bounds filters of TYPE_CONVEX_HULL
uint8 ENTITY_CATEGORIES = 8         # entity categories (EntityFilters, SetEntityInfo)
uint8 SPAWNING_RESOURCE_STRING = 9  # SpawnEntity from resource_string

uint8 ENTITY_STATE_GETTING = 10     # GetEntityState
uint8 ENTITY_STATE_SETTING = 11     # SetEntityState
uint8 ENTITY_INFO_GETTING = 12      # GetEntityInfo
uint8 ENTITY_INFO_SETTING = 13      # SetEntityInfo
uint8 SPAWNABLES = 14               # GetSpawnables

uint8 SIMULATION_RESET = 20         # ResetSimulation, in some scope
uint8 SIMULATION_RESET_TIME = 21    # ... with SCOPE_TIME
uint8 SIMULATION_RESET_STATE = 22   # ... with SCOPE_STATE
uint8 SIMULATION_RESET_SPAWNED = 23 # ... with SCOPE_SPAWNED
uint8 SIMULATION_STATE_GETTING = 24 # GetSimulationState
uint8 SIMULATION_STATE_SETTING = 25 # SetSimulationState
uint8 SIMULATION_STATE_PAUSE = 26   # SetSimulationState to STATE_PAUSED

uint8 STEP_SIMULATION_SINGLE = 31   # StepSimulation with steps = 1
uint8 STEP_SIMULATION_MULTIPLE = 32 # stepping more than one step (StepSimulation or SimulateSteps)
uint8 STEP_SIMULATION_ACTION = 33   # the SimulateSteps action

uint8 WORLD_LOADING = 40            # LoadWorld
uint8 WORLD_RESOURCE_STRING = 41    # LoadWorld from resource_string
uint8 WORLD_TAGS = 42               # world tags and filtering by them
uint8 WORLD_UNLOADING = 43          # UnloadWorld
uint8 WORLD_INFO_GETTING = 44       # GetCurrentWorld
uint8 AVAILABLE_WORLDS = 45         # GetAvailableWorlds

uint8 SPAWNING_ENTITIES = 50        # SpawnEntities

uint16[] features                   # the values above that this simulator implements

string[] spawn_formats              # formats it spawns from besides its own (sdf, urdf, usd, mjcf, ...)
string custom_info                  # anything else a caller should know (documentation, versions)
