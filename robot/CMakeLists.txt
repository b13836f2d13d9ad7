# robot/: value types and the swappable robot interface. Depends on no other
# layer; zlib reads gzip-compressed logs (robot/file_io.h).
find_package(ZLIB REQUIRED)
omnimerge_layer(NAME robot LIBS ZLIB::ZLIB)
