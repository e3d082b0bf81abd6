// The seeddem command line: run, check (and the study tools).
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <exception>
#include <iostream>
#include <thread>

#include "analysis/least_squares.hpp"
#include "app/cmd_analyze.hpp"
#include "app/run_command.hpp"
#include "seeddem/version.hpp"

#if __has_include("app/cmd_doe.hpp")
#include "app/cmd_doe.hpp"
#define SEEDDEM_HAVE_DOE 1
#endif

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  CLI::App app{"SeedDEM: MPI-parallel discrete element simulation for seeder design"};
  app.set_version_flag("--version", std::string("seeddem ") + seeddem::kVersion + " (" +
                                        seeddem::kGitDescribe + ")");
  app.require_subcommand(1);

  seeddem::RunOptions opt;
  auto* run = app.add_subcommand("run", "Run a scene (under mpirun -np N for N ranks)");
  run->add_option("scene", opt.scene_file, "Scene YAML file")->required();
  run->add_option("--set", opt.overrides, "Override an input value: key.path=value (repeatable)");
  run->add_option("--out", opt.out_dir, "Output folder (default out/<scene name>/)");
  run->add_flag("--quiet", opt.quiet, "No progress output");
  auto* restart = run->add_option(
      "--restart", opt.restart,
      "Continue from a checkpoint: CHECKPOINT.h5, or RESULTS.h5[:STEP] / DIR[:STEP] "
      "(the newest, or STEP's, checkpoint in its checkpoints/ folder); without "
      "--set the checkpoint's own --set overrides are applied again");
  run->add_flag("--restart-anyway", opt.restart_anyway,
                "With --restart: continue even if the scene (name, gravity, input text) or the "
                "--set overrides differ from the checkpoint's run (the differences are listed); "
                "particle count, materials, shapes, walls and time step must still match")
      ->needs(restart);

  auto* check = app.add_subcommand("check", "Validate a scene and print derived quantities");
  check->add_option("scene", opt.scene_file, "Scene YAML file")->required();
  check->add_option("--set", opt.overrides, "Override an input value: key.path=value");
  check
      ->add_option("--ranks", opt.ranks,
                   "Also print the expected wall time on N ranks (at an assumed parallel "
                   "efficiency)")
      ->check(CLI::PositiveNumber);

#ifdef SEEDDEM_HAVE_DOE
  add_doe_commands(app);
#endif
  add_analyze_command(app);

  int code = 0;
  try {
    app.parse(argc, argv);
    if (*run) code = seeddem::run_command(opt);
    if (*check) code = seeddem::check_command(opt);
  } catch (const CLI::RuntimeError& e) {
    code = e.get_exit_code();  // a subcommand's own verdict (e.g. doe run: points failed)
  } catch (const CLI::ParseError& e) {
    code = rank == 0 ? app.exit(e) : (e.get_exit_code() == 0 ? 0 : 2);
    if (code != 0) code = 2;
  } catch (const std::exception& e) {
    // A failure on one rank must stop all of them, never hang the others.
    std::cerr << "seeddem: rank " << rank << ": fatal: " << e.what() << std::endl;
    // Give mpirun a moment to forward the message before the abort tears
    // the job down (seen lost on a loaded machine).
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  seeddem::analysis::petsc_finalize_if_initialized();  // before MPI_Finalize
  MPI_Finalize();
  return code;
}
