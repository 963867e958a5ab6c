# Writes OUT: a C++ file defining kinesphere::internal::kSchemaMigrations, one
# entry per schema file in FILES ('|'-separated, already sorted), as raw
# string literals.
string(REPLACE "|" ";" FILES "${FILES}")
set(body "// Generated from schema/*.sql by cmake/embed_schema.cmake. Do not edit.\n")
string(APPEND body "#include \"store/schema_sql.h\"\n\nnamespace kinesphere::internal {\n")
string(APPEND body "const std::vector<SchemaMigration>& SchemaMigrations() {\n")
string(APPEND body "  static const std::vector<SchemaMigration> kMigrations = {\n")
foreach(f IN LISTS FILES)
  get_filename_component(name ${f} NAME)
  string(REGEX MATCH "^[0-9]+" num ${name})
  if(num STREQUAL "")
    message(FATAL_ERROR "schema/${name}: the name must start with its version number")
  endif()
  # "008" as a C++ literal is not a number and "010" is eight: write decimal.
  math(EXPR num "${num}")
  file(READ ${f} sql)
  string(APPEND body "    {${num}, \"${name}\", R\"ks_sql(${sql})ks_sql\"},\n")
endforeach()
string(APPEND body "  };\n  return kMigrations;\n}\n}  // namespace kinesphere::internal\n")
file(WRITE ${OUT}.tmp "${body}")
# Rewritten only when different, so an unchanged schema rebuilds nothing
# (file(COPY_FILE) would need CMake 3.21; the project asks for 3.18).
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})
file(REMOVE ${OUT}.tmp)
