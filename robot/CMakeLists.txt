# robot/: value types and the swappable robot interface. Depends on nothing.
omnimerge_layer(NAME robot)
