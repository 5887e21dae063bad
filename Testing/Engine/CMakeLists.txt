# Unit tests of the engine's GL-free parts (GoogleTest, no GL, no display): the frame plan
# and the layout's shader defines. Label `core`, like the other tests that need no GL.
include(GoogleTest)

add_executable(TestFramePlan TestFramePlan.cxx)
target_link_libraries(TestFramePlan PRIVATE DarkSheetGLEngine GTest::gtest GTest::gtest_main)
gtest_discover_tests(TestFramePlan TEST_PREFIX "Engine." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS core)
