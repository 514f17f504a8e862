// sprawl: the command-line front end. Exit codes (docs/architecture.md): 0 success, 2 bad input (the
// message names the file, the key and what was expected), 1 internal failure.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "apps/commands.h"
#include "core/error.h"
#ifdef SPRAWL_WITH_MPI
#include "mpi/distributed.h"
#endif

namespace {

int run_cli(int argc, char** argv) {
  CLI::App app{
      "sprawl-sim: a multibody testbed for passively self-stabilizing hexapedal runners "
      "(Clark, Cutkosky, Thelen, IMECE2004-62117) on Bullet btMultiBody"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "sprawl-sim 0.1.0");
  sprawl::cli::register_commands(app);
  try {
    app.parse(argc, argv);
    return sprawl::cli::run_selected(app);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const sprawl::InputError& e) {
    std::cerr << "sprawl: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "sprawl: internal error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
#ifdef SPRAWL_WITH_MPI
  sprawl::mpi::Session mpi(argc, argv);  // MPI_Init/Finalize, only under mpirun or srun
  return mpi.finish(run_cli(argc, argv));
#else
  return run_cli(argc, argv);
#endif
}
