#include "server/store/open_job_store.h"

#include <stdexcept>

#include "server/store/sqlite_job_store.h"
#if RLC_WITH_POSTGRESQL
#include "server/store/postgres_job_store.h"
#endif

namespace rlc {

bool IsPostgresLocation(const std::string& location) {
  return location.rfind("postgres://", 0) == 0 || location.rfind("postgresql://", 0) == 0;
}

std::unique_ptr<JobStore> OpenJobStore(const std::string& location, std::int64_t max_db_bytes) {
#if RLC_WITH_POSTGRESQL
  if (IsPostgresLocation(location)) return std::make_unique<PostgresJobStore>(location);
#else
  if (IsPostgresLocation(location)) {
    throw std::invalid_argument("this rlc was built without PostgreSQL (-DRLC_WITH_POSTGRESQL=OFF): " +
                                DescribeLocation(location) + " cannot be opened; use an SQLite file");
  }
#endif
  return std::make_unique<SqliteJobStore>(location, max_db_bytes);
}

std::string DescribeLocation(const std::string& location) {
#if RLC_WITH_POSTGRESQL
  return IsPostgresLocation(location) ? PostgresJobStore::Redact(location) : location;
#else
  // Without libpq nothing is ever connected to; show the scheme and host only.
  if (!IsPostgresLocation(location)) return location;
  const std::size_t start = location.find("://") + 3;
  const std::size_t at = location.find('@', start);
  return location.substr(0, start) + "***" + (at == std::string::npos ? "" : location.substr(at));
#endif
}

}  // namespace rlc
