#pragma once
// What the JobStore implementations share and nothing else uses: job ids, stored JSON, and the
// list cursor format (so that a cursor means the same on every store).

#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

namespace rlc::store_detail {

// Throws StoreUnavailable("job store: corrupt row: <what>").
[[noreturn]] void ThrowCorrupt(std::string_view what);

// Compact JSON text; invalid UTF-8 in strings is replaced, so the text always parses back.
std::string Dump(const nlohmann::json& value);
// Parses stored JSON text; a row that does not parse is corrupt.
nlohmann::json ParseStoredJson(const std::string& text, std::string_view what);

// 16 lowercase hex characters from std::random_device.
std::string NewJobId();

// List cursors: the (created_at, id) of the last job of a page, as the 16 hex digits of the
// double's bit pattern (exact) followed by the id. Only URL-safe characters. DecodeCursor throws
// std::invalid_argument on anything EncodeCursor cannot have made.
std::string EncodeCursor(double created_at, const std::string& id);
std::pair<double, std::string> DecodeCursor(const std::string& cursor);

}  // namespace rlc::store_detail
