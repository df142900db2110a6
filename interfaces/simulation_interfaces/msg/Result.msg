# The outcome of a call to one of the standard simulation services. Services add their own
# codes above 100.

uint8 RESULT_FEATURE_UNSUPPORTED = 0  # the simulator lacks this feature or option (see GetSimulatorFeatures)
uint8 RESULT_OK = 1
uint8 RESULT_NOT_FOUND = 2            # nothing matches the input (e.g. an unknown entity name)
uint8 RESULT_INCORRECT_STATE = 3      # the simulator's state does not allow the call
uint8 RESULT_OPERATION_FAILED = 4     # supported and well-formed, yet it failed: see error_message

uint8 result                          # one of the codes above (or a service's own)
string error_message                  # what went wrong, when that helps
