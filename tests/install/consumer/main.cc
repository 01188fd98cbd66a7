// rlc_consumer PROBLEM.json: the passive cycle through the installed library's entry point (the
// same JSON as `rlc passive`), then a bad problem's error pointer.
#include <fstream>
#include <iostream>

#include <rlc/common/input_error.h>
#include <rlc/common/version.h>
#include <rlc/solver/run.h>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  std::ifstream in(argv[1]);
  nlohmann::json problem = nlohmann::json::parse(in);
  std::cout << rlc::RunPassive(problem).dump(2) << "\n";
  problem["terrain"]["distribution"]["low"] = 1000;
  try {
    rlc::RunPassive(problem);
  } catch (const rlc::InputError& e) {
    std::cerr << "rlc " << rlc::kVersion << ": " << e.pointer() << "\n";
    return 0;
  }
  return 1;
}
