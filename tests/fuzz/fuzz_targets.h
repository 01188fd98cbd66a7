#pragma once
// The bodies of the fuzz targets, shared by the libFuzzer programs (tests/fuzz/fuzz_*.cc) and
// the regression suite (tests/fuzz_regression_test.cc), which replays every input in
// tests/fuzz/regressions/ in the normal build. Each check runs one input and returns "" or what
// was wrong; bad input must end in an InputError (or, for the API, a 4xx or 503), so any other
// exception escapes to the caller as a finding.

#include <string>

namespace rlc::fuzz {

// Problem JSON text: ParseJsonText, ParseProblem, the sample layout.
std::string CheckProblemText(const std::string& text);
// Result JSON text: LoadResult, PhaseData, a warm start of the result's own problem from it.
std::string CheckResultText(const std::string& text);
// One request (METHOD PATH?QUERY, header lines, a blank line, the body) through Api::Handle over
// a fresh in-memory store; "{solve}", "{queued}", "{simulation}" stand for stored jobs' ids.
std::string CheckApiRequest(const std::string& input);

}  // namespace rlc::fuzz
