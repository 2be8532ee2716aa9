// rescan: command-line front end. The only place that prints results or chooses exit codes:
//   0 success, 1 internal or environment failure (disk full, permission denied, no device), 2 bad input or
//   usage, 3 a batch finished with failed scenes.
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "engine/cli/commands.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/log.h"
#include "engine/core/text.h"

namespace rescan::cli {
GlobalOptions& globalOptions() {
  static GlobalOptions options;
  return options;
}
bool parseZUp(const std::string& up) {
  if (up == "y" || up == "Y") return false;
  if (up == "z" || up == "Z") return true;
  throw InvalidArgument("--up must be 'y' or 'z', got '" + up + "'");
}
}  // namespace rescan::cli

int main(int argc, char** argv) {
  using namespace rescan;
  CLI::App app{
      "rescan: inductive instance segmentation of indoor rescans (Halber et al., ICCV 2019).\n"
      "Keeps every object's identity, class, pose and shape across repeated 3D scans of a room.",
      "rescan"};
  app.set_version_flag("--version", "rescan 0.1.0");
  app.require_subcommand(1);
  app.fallthrough();  // global options (-v, -q, -j) work before or after the command name
  auto& g = cli::globalOptions();
  for (int i = 0; i < argc; ++i) g.command_line += (i ? " " : "") + std::string(i ? argv[i] : "rescan");
  app.add_flag("-v,--verbose", g.verbosity, "More log output on stderr (-v info, -vv debug)");
  app.add_flag("-q,--quiet", g.quiet, "Only errors on stderr");
  app.add_option("-j,--threads", g.threads, "Worker threads (0 = all cores; results do not depend on it)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--device", g.device,
                 "Kernel implementation: auto (Vulkan if a device works, else CPU, with a warning), cpu, vulkan")
      ->check(CLI::IsMember({"auto", "cpu", "vulkan"}))
      ->capture_default_str();

  std::unique_ptr<tbb::global_control> threads;
  app.parse_complete_callback([&] {
    log::setLevel(g.quiet ? log::Level::kError
                  : g.verbosity >= 2 ? log::Level::kDebug
                  : g.verbosity == 1 ? log::Level::kInfo
                                     : log::Level::kWarn);
    if (g.threads > 0)
      threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      static_cast<std::size_t>(g.threads));
  });

  cli::addInfoCommand(app);
  cli::addInitCommand(app);
  cli::addEvalCommand(app);
  cli::addExportEvalCommand(app);
  cli::addBaselineCommand(app);
  cli::addStepCommand(app);
  cli::addRunCommand(app);
  cli::addTrackCommand(app);
  cli::addBatchCommand(app);
  cli::addReportCommand(app);
  cli::addDemoCommand(app);
  cli::addAblateCommand(app);
  cli::addSynthCommand(app);
  cli::addProposeCommand(app);
  cli::addRenderCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "rescan: error: %s (see rescan --help)\n", text::printable(e.what()).c_str());
    return 2;
  } catch (const fs::EnvironmentError& e) {
    std::fprintf(stderr, "rescan: error: %s\n", text::printable(e.what()).c_str());
    return 1;
  } catch (const IoError& e) {
    std::fprintf(stderr, "rescan: error: %s\n", text::printable(e.what()).c_str());
    return 2;
  } catch (const InvalidArgument& e) {
    std::fprintf(stderr, "rescan: error: %s\n", text::printable(e.what()).c_str());
    return 2;
  } catch (const GpuError& e) {
    std::fprintf(stderr, "rescan: error: %s\n", text::printable(e.what()).c_str());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "rescan: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rescan: internal error: %s\n", text::printable(e.what()).c_str());
    return 1;
  }
  return g.exit_code;
}
