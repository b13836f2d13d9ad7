# nav/: SLAM, scan matching, place recognition, map merging, exploration.
# Links omnimerge::robot and third-party maths/vision only: never sim, render,
# hw (tests/layering_test.cc enforces it on the sources).
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)
omnimerge_layer(NAME nav LIBS omnimerge::robot Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres Threads::Threads)
# The scan projection and matching hot loops compare floats inside branch-free
# selects; without this flag GCC keeps those as branches (an FP compare might
# trap) and does not vectorise them. It changes no result: nothing here reads
# floating-point exception flags.
set_source_files_properties(scan/polar_scan.cc scan/psm.cc PROPERTIES COMPILE_OPTIONS
                            -fno-trapping-math)
