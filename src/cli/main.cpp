// esvo-cli: the thin executable. Everything it does lives in the library and in cli/commands.
#include "cli/commands.hpp"

int main(int argc, char** argv) { return esvo::cli::run_command(argc, argv); }
