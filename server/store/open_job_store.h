#pragma once
// Picks the JobStore for a location: a PostgreSQL connection URL (postgres://... or
// postgresql://...) opens a PostgresJobStore; anything else is an SQLite file name or URI.

#include <memory>
#include <string>

#include "server/store/job_store.h"

namespace rlc {

bool IsPostgresLocation(const std::string& location);
// Throws StoreUnavailable like the store's constructor.
std::unique_ptr<JobStore> OpenJobStore(const std::string& location);
// The location with any password hidden, for logs.
std::string DescribeLocation(const std::string& location);

}  // namespace rlc
