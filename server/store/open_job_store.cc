#include "server/store/open_job_store.h"

#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"

namespace rlc {

bool IsPostgresLocation(const std::string& location) {
  return location.rfind("postgres://", 0) == 0 || location.rfind("postgresql://", 0) == 0;
}

std::unique_ptr<JobStore> OpenJobStore(const std::string& location, std::int64_t max_db_bytes) {
  if (IsPostgresLocation(location)) return std::make_unique<PostgresJobStore>(location);
  return std::make_unique<SqliteJobStore>(location, max_db_bytes);
}

std::string DescribeLocation(const std::string& location) {
  return IsPostgresLocation(location) ? PostgresJobStore::Redact(location) : location;
}

}  // namespace rlc
