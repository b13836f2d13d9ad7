# render/: headless EGL context, world scene, catadioptric mirror rendering.
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLESV2 REQUIRED IMPORTED_TARGET glesv2)
omnimerge_layer(NAME render LIBS omnimerge::robot omnimerge::worlds Eigen3::Eigen ${OpenCV_LIBS}
                PkgConfig::EGL PkgConfig::GLESV2)
