# io: scene files (parse, validate, resolve defaults) and run folders (VTU/PVD
# frames, energy.csv, run.json, funnel.vtp). The only module that writes files.
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOCore IOXML IOXMLParser)

# The built-in default scene: resources/scenes/default.json compiled in as a
# raw string, regenerated whenever the JSON file changes.
set(SANDPILE_DEFAULT_SCENE_JSON ${PROJECT_SOURCE_DIR}/resources/scenes/default.json)
set(SANDPILE_DEFAULT_SCENE_CPP ${CMAKE_CURRENT_BINARY_DIR}/default_scene_text.cpp)
add_custom_command(
  OUTPUT ${SANDPILE_DEFAULT_SCENE_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${SANDPILE_DEFAULT_SCENE_JSON} -DOUTPUT=${SANDPILE_DEFAULT_SCENE_CPP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  DEPENDS ${SANDPILE_DEFAULT_SCENE_JSON} ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  COMMENT "Embedding resources/scenes/default.json"
  VERBATIM)

sandpile_add_library(sandpile_io
  SOURCES scene_json.cpp json_text.cpp scene_reader.cpp scene_validate.cpp pair_coefficients.cpp atomic_file.cpp checkpoint_file.cpp funnel_mesh.cpp run_writer.cpp run_reader.cpp vtk_output.cpp pvtu_writer.cpp
          ${SANDPILE_DEFAULT_SCENE_CPP}
  DEPS sandpile_solver nlohmann_json::nlohmann_json ${VTK_LIBRARIES})
# VTK headers are third-party: SYSTEM, so our warning flags stay quiet for them.
get_target_property(_sandpile_vtk_includes VTK::CommonCore INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(sandpile_io SYSTEM PRIVATE ${_sandpile_vtk_includes})
