# What an entity is.

EntityCategory category   # its broad kind
string description        # for people; optional
string[] tags             # for filtering; optional
