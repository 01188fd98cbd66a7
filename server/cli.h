#pragma once
// The `rlc` command line: every command prints JSON on stdout (progress and logs on stderr) and
// exits non-zero with a one-line message on bad input (2) or a failed computation (1).

#include <iosfwd>
#include <string>
#include <vector>

namespace rlc {

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace rlc
