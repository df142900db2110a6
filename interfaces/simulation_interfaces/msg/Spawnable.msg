# Something SpawnEntity can make.

string uri                 # give it as SpawnEntity's uri
string description         # for people; optional
Bounds spawn_bounds        # a volume it fits in; optional
