# cmake -DINPUT=file.json -DOUTPUT=file.cpp -P embed_text.cmake
# Writes a C++ source defining sp::io::detail::defaultSceneJsonText() as a raw string.
file(READ ${INPUT} content)
string(FIND "${content}" ")sandpile_scene\"" bad)
if(NOT bad EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter )sandpile_scene\"")
endif()
set(text "// Generated from ${INPUT} by io/embed_text.cmake. Do not edit.\n")
string(APPEND text "#include <string_view>\nnamespace sp::io::detail {\n")
string(APPEND text "std::string_view defaultSceneJsonText() {\n  static constexpr const char* kText = R\"sandpile_scene(")
string(APPEND text "${content}")
string(APPEND text ")sandpile_scene\";\n  return kText;\n}\n}  // namespace sp::io::detail\n")
file(WRITE ${OUTPUT} "${text}")
