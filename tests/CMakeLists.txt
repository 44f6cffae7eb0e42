find_package(GTest REQUIRED)
include(GoogleTest)

# t2m_add_test(NAME SOURCES... LIBS ... [ENV VAR=VALUE...]): one test executable per unit under test.
function(t2m_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;ENV" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE T2M_SHARED_DIR="${T2M_SHARED_DIR}"
                                             T2M_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(T_ENV)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 ENVIRONMENT "${T_ENV}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

# Each layer lists its tests in its own file, so the layers can grow independently.
include(skeleton_tests.cmake)
if(T2M_BUILD_MODEL)
  include(model_tests.cmake OPTIONAL)
endif()
if(T2M_BUILD_RENDER)
  include(render_tests.cmake OPTIONAL)
endif()
if(T2M_BUILD_APP)
  include(app_tests.cmake OPTIONAL)
endif()
# Fuzz regressions, atomic writes and faults (after the layers: it uses whichever are built).
include(reliability_tests.cmake OPTIONAL)
