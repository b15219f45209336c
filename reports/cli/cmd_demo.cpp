// vnmpc demo: the whole pipeline on the bundled data, as far as it is built.

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "model/interval.h"
#include "reports/cli/cli_common.h"
#include "reports/output_files.h"

namespace vnmpc::cli {

namespace {

struct DemoOptions {
  std::string out = "vnmpc-demo";
};

struct StageResult {
  std::string name;
  bool built = false;
  std::string markdown;  // the report section
};

StageResult interval_stage() {
  StageResult r{"interval arithmetic", true, {}};
  std::ostringstream md;
  const Interval tenth = Interval::decimal("0.1");
  const Interval sum = tenth + tenth + tenth;
  md << "Rigorous outward rounding (round-to-nearest plus outward ulp steps, MPFI-checked).\n\n"
     << "- 0.1 as an interval: `" << to_string(tenth) << "`\n"
     << "- 0.1 + 0.1 + 0.1 = `" << to_string(sum)
     << "` (contains 0.3: " << (sum.contains(0.3) ? "yes" : "no") << ")\n"
     << "- pi = `" << to_string(pi()) << "`, sin(pi) = `" << to_string(sin(pi())) << "`\n";
  r.markdown = md.str();
  return r;
}

std::vector<StageResult> not_built_stages() {
  return {
      {"filters (Butterworth, Parks-McClellan)", false, {}},
      {"identification (SIVIA, LSMI)", false, {}},
      {"validated simulation and coverage", false, {}},
      {"validated NMPC", false, {}},
  };
}

int run_demo(const DemoOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<StageResult> stages;
  status("demo: interval arithmetic ...");
  stages.push_back(interval_stage());
  for (auto& s : not_built_stages()) {
    status("demo: " + s.name + ": not built yet, skipped");
    stages.push_back(std::move(s));
  }

  std::ostringstream md;
  md << "# vnmpc demo report\n\n| stage | status |\n|---|---|\n";
  for (const auto& s : stages)
    md << "| " << s.name << " | " << (s.built ? "ran" : "not built yet") << " |\n";
  for (const auto& s : stages) {
    if (s.built) md << "\n## " << s.name << "\n\n" << s.markdown;
  }
  reports::OutputSet out;
  const std::filesystem::path dir(options.out);
  out.add(dir / "report.md", md.str());
  out.commit();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  status("demo: wrote " + (dir / "report.md").string() + " in " + std::to_string(seconds) + " s");
  return 0;
}

}  // namespace

Subcommand add_demo(CLI::App& root) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* app = root.add_subcommand("demo", "Run the whole pipeline on the bundled data");
  app->add_option("--out", options->out, "Output folder for report.md and its figures")
      ->capture_default_str();
  return {app, [options] { return run_demo(*options); }};
}

}  // namespace vnmpc::cli
