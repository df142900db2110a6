# Selects by tags.

string[] tags                 # empty: no filtering by tags

uint8 FILTER_MODE_ANY = 0     # at least one of the tags
uint8 FILTER_MODE_ALL = 1     # every one of the tags

uint8 filter_mode
