#pragma once
// Force-included into the fuzz build of firmware/src/config.cpp: toml++'s internal assertions
// off, as in the release build the appliance links. One of them fails on malformed table
// headers such as "[\x]" (upstream marzer/tomlplusplus#301, where the library then reports a
// parse error), and would stop every run there; these targets are for scanforge's own code.
#define TOML_ASSERT(expr) ((void)0)
