# worlds/: world files, loaders (assimp), built-in lab worlds, procedural generator.
find_package(assimp REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
omnimerge_layer(NAME worlds LIBS omnimerge::robot omnimerge::config assimp::assimp Eigen3::Eigen
                ${OpenCV_LIBS})
# LoadWorld() finds the built-in worlds in the source tree's worlds/data.
omnimerge_path_definitions(omnimerge_worlds)
