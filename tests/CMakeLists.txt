# Each module keeps its tests in a folder of its own; every folder here with a
# CMakeLists.txt is added, so parallel work does not edit one shared list.
# sandpile_add_test(name SOURCES ... DEPS ... [LABELS ...] [TIMEOUT s])
function(sandpile_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${SANDPILE_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE"
    DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(child ${children})
  get_filename_component(child_name ${child} NAME)
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt AND NOT child_name IN_LIST SANDPILE_SKIP_MODULES)
    add_subdirectory(${child})
  endif()
endforeach()
