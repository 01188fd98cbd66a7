#pragma once
// A solve's result or a simulation's as tables for analysis tools (`rlc export`, GET
// .../export): CSV, one table, or npz, every table as numpy arrays (common/npz.h).
//   result:      "tape" (t, each state, each input, S_i_j per knot), "samples" (per terrain sample)
//   simulation:  "walkers" (per walker), "trajectories" (the recorded steps, one row per state)
// Throws InputError naming the field when the document is neither, or the table is unknown.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rlc {

// The tables a document has, its default first.
std::vector<std::string> ExportTables(const nlohmann::json& document);
// One table as RFC 4180 CSV with a header row; `table` "" is the default one.
std::string ExportCsv(const nlohmann::json& document, const std::string& table = "");
// Every table's columns as arrays of an .npz archive (numpy.load reads it).
std::string ExportNpz(const nlohmann::json& document);

}  // namespace rlc
