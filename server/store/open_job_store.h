#pragma once
// Picks the JobStore for a location: a PostgreSQL connection URL (postgres://... or
// postgresql://...) opens a PostgresJobStore; anything else is an SQLite file name or URI.

#include <cstdint>
#include <memory>
#include <string>

#include "server/store/job_store.h"

namespace rlc {

bool IsPostgresLocation(const std::string& location);
// Throws StoreUnavailable like the store's constructor. `max_db_bytes` > 0 caps an SQLite file's
// size (it then fails as on a full disk); a PostgreSQL server's space is its administrator's.
std::unique_ptr<JobStore> OpenJobStore(const std::string& location, std::int64_t max_db_bytes = 0);
// The location with any password hidden, for logs.
std::string DescribeLocation(const std::string& location);

}  // namespace rlc
