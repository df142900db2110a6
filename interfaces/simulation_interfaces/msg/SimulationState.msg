# The state a simulation is in (GetSimulationState) or is asked to go to (SetSimulationState).

uint8 STATE_STOPPED = 0        # paused and reset; it can be played (or started paused)
uint8 STATE_PLAYING = 1        # time runs
uint8 STATE_PAUSED = 2         # time stands still; play or stop from here
uint8 STATE_QUITTING = 3       # the simulator stops, then closes
uint8 STATE_NO_WORLD = 4       # no world is loaded
uint8 STATE_LOADING_WORLD = 5  # a world is being loaded

uint8 state
