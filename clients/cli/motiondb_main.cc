// The `motiondb` command-line client and offline tool (CONTRACT.md).
#include "clients/cli/commands.h"

int main(int argc, char** argv) { return motiondb::cli::RunMain(argc, argv); }
