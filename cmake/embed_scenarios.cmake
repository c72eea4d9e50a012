# Turns the built-in scenario files (scenarios/*.json) into a C++ source, so that the files in
# the repository are the one definition the tool, the tests and the docs share.
# Inputs: OUT (the .cpp to write), FILES (json files separated by '|').
string(REPLACE "|" ";" FILES "${FILES}")
set(body "// Generated from scenarios/*.json by cmake/embed_scenarios.cmake. Do not edit.\n")
string(APPEND body "#include \"embedded.hpp\"\n\nnamespace ftnav::detail {\n")
string(APPEND body "const std::vector<EmbeddedScenario>& embedded_scenarios() {\n")
string(APPEND body "  static const std::vector<EmbeddedScenario> all = {\n")
foreach(f IN LISTS FILES)
  get_filename_component(name ${f} NAME_WE)
  file(READ ${f} text)
  string(APPEND body "    {\"${name}\", R\"ftnav_json(${text})ftnav_json\"},\n")
endforeach()
string(APPEND body "  };\n  return all;\n}\n}  // namespace ftnav::detail\n")
file(WRITE ${OUT}.tmp "${body}")
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
