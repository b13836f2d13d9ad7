# sim/: Box2D base dynamics, Bullet 3D collision/ray world, simulated devices.
find_package(Bullet REQUIRED)
find_package(box2d REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
add_library(omnimerge_bullet INTERFACE)
target_include_directories(omnimerge_bullet SYSTEM INTERFACE ${BULLET_INCLUDE_DIRS})
target_link_libraries(omnimerge_bullet INTERFACE ${BULLET_LIBRARIES})
omnimerge_layer(NAME sim LIBS omnimerge::robot omnimerge::worlds omnimerge::render
                omnimerge_bullet box2d::box2d Eigen3::Eigen)
