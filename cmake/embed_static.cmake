# Writes OUT: a C++ file defining kinesphere::internal::StaticFiles(), the
# files of src/serve/static/ (FILES, '|'-separated) as raw string literals,
# so that kinesphere-serve serves its own scripts (no CDN, no file beside
# the program).
string(REPLACE "|" ";" FILES "${FILES}")
set(body "// Generated from src/serve/static/ by cmake/embed_static.cmake. Do not edit.\n")
string(APPEND body "#include \"serve/static_files.h\"\n\nnamespace kinesphere::internal {\n")
string(APPEND body "const std::vector<StaticFile>& StaticFiles() {\n")
string(APPEND body "  static const std::vector<StaticFile> kFiles = {\n")
foreach(f IN LISTS FILES)
  get_filename_component(name ${f} NAME)
  file(READ ${f} text)
  string(FIND "${text}" ")ks_static\"" bad)
  if(NOT bad EQUAL -1)
    message(FATAL_ERROR "${f} holds the literal's end marker")
  endif()
  string(APPEND body "    {\"${name}\", R\"ks_static(${text})ks_static\"},\n")
endforeach()
string(APPEND body "  };\n  return kFiles;\n}\n}  // namespace kinesphere::internal\n")
file(WRITE ${OUT}.tmp "${body}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
file(REMOVE ${OUT}.tmp)
