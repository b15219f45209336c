// vnmpc generate: synthetic recordings from the plant of filters/synthetic_plant.h.

#include <algorithm>
#include <filesystem>
#include <memory>

#include "filters/synthetic_plant.h"
#include "reports/cli/cli_common.h"
#include "reports/output_files.h"

namespace vnmpc::cli {

namespace {

struct GenerateOptions {
  std::string scenario;
  std::string out;
  std::vector<std::string> effects;
  PlantOptions plant;
};

int run_generate(const GenerateOptions& o) {
  const auto names = scenario_names();
  if (std::find(names.begin(), names.end(), o.scenario) == names.end()) {
    throw UsageError("--scenario: expected identification, a, b, c or d, got '" + o.scenario + "'");
  }
  if (o.out.size() < 5 || o.out.substr(o.out.size() - 4) != ".csv")
    throw UsageError("--out: expected a .csv path");
  PlantOptions plant = o.plant;
  if (!o.effects.empty()) {
    plant.effects.clear();
    for (const auto& name : o.effects) {
      if (name == "none") continue;
      try {
        plant.effects.push_back(parse_plant_effect(name));
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--effects: ") + e.what());
      }
    }
  }
  const SyntheticRecording r = generate_recording(o.scenario, plant);
  const std::string stem = o.out.substr(0, o.out.size() - 4);
  reports::OutputSet out;
  out.add(o.out, recording_csv(r.recording));
  out.add(stem + ".meta.json", meta_json(r.recording.meta));
  out.add(stem + ".truth.json", truth_json(r.truth));
  out.commit();
  status("generate: " + o.scenario + " (seed " + std::to_string(o.plant.seed) +
         (o.plant.ideal ? ", ideal" : "") + "), " + std::to_string(r.recording.t.size()) +
         " samples -> " + o.out + " (+ .meta.json, .truth.json)");
  return 0;
}

}  // namespace

Subcommand add_generate(CLI::App& root) {
  auto o = std::make_shared<GenerateOptions>();
  CLI::App* app =
      root.add_subcommand("generate", "Synthetic recording from a plant richer than the model");
  app->add_option("--scenario", o->scenario, "identification | a | b | c | d")->required();
  app->add_option("--out", o->out,
                  "REC.csv (REC.meta.json and REC.truth.json are written beside it)")
      ->required();
  app->add_option("--seed", o->plant.seed, "Seed of the true parameters and the noise")
      ->capture_default_str();
  app->add_flag("--ideal", o->plant.ideal,
                "Only encoder quantisation: no Coulomb friction, lag, jitter, input noise");
  app->add_option(
         "--effects", o->effects,
         "Plant effects on (comma list of coulomb,lag,input-noise,jitter, or none); default all")
      ->delimiter(',');
  app->add_option("--fs", o->plant.fs_hz, "Sampling rate (Hz)")
      ->capture_default_str()
      ->check(within(PlantOptions::kMinFsHz, PlantOptions::kMaxFsHz));
  return {app, [o] { return run_generate(*o); }};
}

}  // namespace vnmpc::cli
