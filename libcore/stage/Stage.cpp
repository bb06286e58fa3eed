#include "stage/Stage.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <thread>

#include "base/Error.h"
#include "base/Log.h"

#ifndef SIMULCAP_VERSION
#define SIMULCAP_VERSION "unknown"
#endif

namespace simulcap {

const char* simulcapVersion() { return SIMULCAP_VERSION; }

StageOutput& StageContext::openOutput(const std::vector<std::pair<std::string, fs::path>>& inputs) {
  if (!spec_.writesOutput) throw std::logic_error("stage declares no output");
  StageOutput::Identity id;
  id.stage = spec_.name;
  id.version = simulcapVersion();
  id.inputs = OrderedJson::object();
  std::vector<fs::path> paths;
  for (const auto& [name, p] : inputs) {
    id.inputs[name] = fs::weakly_canonical(fs::absolute(p)).string();
    paths.push_back(p);
  }
  id.options = args_.recorded();
  id.config =
      spec_.configSections.empty() ? OrderedJson::object() : config_.sections(spec_.configSections);
  id.seed = seed_;
  output_ = std::make_unique<StageOutput>(args_.value("output"), std::move(id), paths);
  return *output_;
}

namespace {

/// configs/<folder>/<name>.jsonc of a stage's preset; UsageError listing the presets there.
fs::path presetFile(const CommandSpec& spec, const std::string& name) {
  const fs::path dir = Config::defaultDirectory() / spec.presetFolder;
  const fs::path file = dir / (name + ".jsonc");
  const bool plain = !name.empty() && name.find('/') == std::string::npos && name[0] != '.';
  if (plain && fs::is_regular_file(file)) return file;
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".jsonc") names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  throw UsageError("unknown preset \"" + name + "\" (" + dir.string() + " has: " +
                   (list.empty() ? "none" : list) + ")");
}

}  // namespace

int runStage(int argc, char** argv, const CommandSpec& rawSpec,
             const std::function<void(StageContext&)>& body) {
  const CommandSpec spec = withCommonOptions(rawSpec);
  const std::string prog = "simulcap-" + spec.name;
  std::unique_ptr<StageContext> ctx;
  try {
    Arguments args = parseCommandLine(spec, argc, argv);
    if (args.given("help")) {
      std::cout << helpText(spec);
      return kExitOk;
    }
    if (args.given("quiet")) setVerbosity(Verbosity::kQuiet);
    if (args.given("verbose")) setVerbosity(Verbosity::kVerbose);

    Config config = Config::loadDefaults(Config::defaultDirectory() / "default.jsonc");
    if (!spec.presetFolder.empty()) config.overlayFile(presetFile(spec, args.value("preset")));
    for (const auto& file : args.values("config")) config.overlayFile(file);
    for (const auto& assignment : args.values("set")) config.set(assignment);
    if (args.given("print-config")) {
      const OrderedJson shown =
          spec.configSections.empty() ? config.tree() : config.sections(spec.configSections);
      std::cout << shown.dump(2) << "\n";
      return kExitOk;
    }

    int threads = args.intValue("threads");
    if (threads < 0) throw UsageError("--threads must be >= 0");
    if (threads == 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    const int seed = args.intValue("seed");

    if (spec.writesOutput) StageOutput::checkTarget(args.value("output"), {});
    ctx.reset(new StageContext(spec, std::move(args), std::move(config), seed, threads));
    body(*ctx);
    if (ctx->output()) ctx->output()->commit(threads);
    return kExitOk;
  } catch (const InputError& e) {
    if (ctx && ctx->output() && ctx->output()->createdNow()) ctx->output()->discard();
    std::fprintf(stderr, "%s: error: %s\n", prog.c_str(), e.what());
    return kExitBadInput;
  } catch (const UsageError& e) {
    if (ctx && ctx->output() && ctx->output()->createdNow()) ctx->output()->discard();
    std::fprintf(stderr, "%s: error: %s\n", prog.c_str(), e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: failed: %s\n", prog.c_str(), e.what());
    return kExitFailure;
  }
}

int runStageCommands(int argc, char** argv, const std::string& tool, const std::string& summary,
                     std::vector<StageCommand> commands) {
  const std::string prog = "simulcap-" + tool;
  const std::string first = argc > 1 ? argv[1] : "";
  if (first.empty() || first == "--help" || first == "-h") {
    std::ostringstream os;
    os << prog << ": " << summary << "\n\nusage: " << prog << " COMMAND [options]\n"
       << "       " << prog << " COMMAND --help\n\ncommands:\n";
    for (const auto& c : commands) {
      os << "  " << c.spec.name << std::string(c.spec.name.size() < 22 ? 22 - c.spec.name.size() : 1, ' ')
         << c.spec.summary << "\n";
    }
    CommandSpec common;
    common.name = tool;
    common.writesOutput = false;
    const std::string help = helpText(withCommonOptions(common));
    os << help.substr(help.find("\ncommon options:"));
    (first.empty() ? std::cerr : std::cout) << os.str();
    return first.empty() ? kExitBadInput : kExitOk;
  }
  for (auto& c : commands) {
    if (c.spec.name != first) continue;
    c.spec.name = tool + " " + c.spec.name;
    return runStage(argc - 1, argv + 1, c.spec, c.body);
  }
  std::fprintf(stderr, "%s: error: unknown command \"%s\" (see --help)\n", prog.c_str(), first.c_str());
  return kExitBadInput;
}

}  // namespace simulcap
