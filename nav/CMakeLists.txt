# nav/: SLAM, scan matching, place recognition, map merging, exploration.
# Links omnimerge::robot and third-party maths/vision only: never sim, render,
# hw (tests/layering_test.cc enforces it on the sources).
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Ceres REQUIRED)
omnimerge_layer(NAME nav LIBS omnimerge::robot Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres)
