# tests/: cross-layer tests (simulator in the loop, scenarios), linked to every layer and the app.
file(GLOB cross_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc")
omnimerge_tests(NAME cross_layer_test SOURCES ${cross_tests}
                LIBS omnimerge::robot omnimerge::config omnimerge::worlds omnimerge::render
                     omnimerge::sim omnimerge::hw omnimerge::nav omnimerge_app)
