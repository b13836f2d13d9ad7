# config/: the one YAML loader, used at the program's edge (app/, world files).
find_package(yaml-cpp REQUIRED)
omnimerge_layer(NAME config LIBS omnimerge::robot yaml-cpp)
