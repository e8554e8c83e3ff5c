// drc: the command-line front of the drc library (see drc_command.h).
#include <iostream>
#include <string>
#include <vector>

#include "clients/drc/drc_command.h"

int main(int argc, char** argv) {
  return drc::cli::RunDrcCommand(std::vector<std::string>(argv + 1, argv + argc), std::cin, std::cout, std::cerr);
}
