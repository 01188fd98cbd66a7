#include <iostream>

#include "server/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return rlc::RunCli(args, std::cout, std::cerr);
}
