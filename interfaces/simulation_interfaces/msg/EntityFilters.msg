# What an entity query returns: the entities that pass every filter given.

string filter                 # a POSIX extended regular expression on the names; empty: all
EntityCategory[] categories   # any of these categories; empty: all
TagsFilter tags               # tags (see TagsFilter)
Bounds bounds                 # entities overlapping these bounds; empty: all
