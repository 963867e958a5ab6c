// The schema migrations compiled in from schema/*.sql (generated source).
#ifndef KINESPHERE_STORE_SCHEMA_SQL_H_
#define KINESPHERE_STORE_SCHEMA_SQL_H_

#include <vector>

namespace kinesphere::internal {

struct SchemaMigration {
  int version;       // the file's number prefix; user_version after applying
  const char* name;  // file name, for messages
  const char* sql;
};

// In ascending version order.
const std::vector<SchemaMigration>& SchemaMigrations();

}  // namespace kinesphere::internal

#endif  // KINESPHERE_STORE_SCHEMA_SQL_H_
