# hw/: real drivers (Hokuyo SCIP 2.0, Pioneer P2OS, camera) and device emulators.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Threads REQUIRED)
omnimerge_layer(NAME hw LIBS omnimerge::robot omnimerge::config ${OpenCV_LIBS} Threads::Threads util)

