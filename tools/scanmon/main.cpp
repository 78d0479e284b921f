// scanmon: the laptop-side monitor of the scanforge appliance (CONTRACTS.md, docs/scanmon.md).
#include <iostream>

#include "scanmon/options.hpp"
#include "scanmon/run.hpp"

int main(int argc, char** argv) {
  sf::scanmon::Options options;
  if (const int exit_code = sf::scanmon::parse_options(argc, argv, options); exit_code >= 0) return exit_code;
  return sf::scanmon::run(options, std::cout, std::cerr);
}
