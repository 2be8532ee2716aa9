// rescan propose --model <store> --scan <ply> --out poses.json: pose proposals (Rescan section 3.3) of
// every dynamic object of a model in a new scan, for inspection.
#include <cstdio>
#include <memory>

#include "engine/cli/commands.h"
#include "engine/cli/pipeline_options.h"
#include "engine/cli/scan_input.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/gpu/context.h"
#include "engine/propose/proposal_json.h"
#include "engine/propose/propose.h"
#include "engine/store/model_store.h"

namespace rescan::cli {
namespace {

struct ProposeOptions {
  std::string model, scan, out, variant = "point";
  ScanOptions input;
  int yaw_steps = 10;
  float grid_step = 0.10f;
  std::size_t max_candidates = 32;
  bool icp_everywhere = false;
  std::uint64_t seed = 0;
};

void runPropose(const ProposeOptions& o) {
  const TemporalModel model = store::loadModel(o.model);
  const ScanInput in = loadScan(o.scan, o.input);
  propose::ProposeParams p;
  p.yaw_steps = o.yaw_steps;
  p.grid_step = o.grid_step;
  p.max_candidates = o.max_candidates;
  p.icp_everywhere = o.icp_everywhere;
  p.seed = o.seed;
  if (o.variant == "plane") p.score.variant = kernels::ScoreVariant::kPointToPlane;
  else if (o.variant != "point") throw InvalidArgument("--score must be 'point' or 'plane', got '" + o.variant + "'");
  const std::unique_ptr<gpu::Context> ctx = openDevice();
  const propose::ProposeResult r = propose::proposePoses(model, in.cloud, ctx.get(), p);
  fs::writeFileAtomic(o.out, propose::proposalJson(r, model.classes));
  std::printf("device      %s\n", r.device.c_str());
  std::printf("objects     %zu dynamic\n", r.proposals.objects.size());
  std::size_t total = 0;
  for (const auto& ob : r.proposals.objects) total += ob.candidates.size();
  std::printf("candidates  %zu\n", total);
  std::printf("poses       %zu scored\n", r.poses_scored);
  std::printf("seconds     %.3f (field %.3f)\n", r.seconds, r.field_seconds);
  std::printf("out         %s\n", o.out.c_str());
}

}  // namespace

void addProposeCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("propose", "Pose proposals of the model's dynamic objects in a new scan (JSON)");
  auto o = std::make_shared<ProposeOptions>();
  cmd->add_option("--model", o->model, "Model store folder (rescan init)")->required();
  cmd->add_option("--scan", o->scan, "The new scan (PLY; normals estimated when missing)")->required();
  cmd->add_option("--out", o->out, "poses.json to write")->required();
  addScanOptions(cmd, o->input);
  cmd->add_option("--yaw-steps", o->yaw_steps, "Yaw samples over 360 degrees")->capture_default_str()->check(CLI::Range(1, 3600));
  cmd->add_option("--grid-step", o->grid_step, "Translation grid step, metres")->capture_default_str();
  cmd->add_option("--max-candidates", o->max_candidates, "Candidates kept per object")->capture_default_str();
  cmd->add_option("--score", o->variant, "Score variant: point (point distance) or plane (point-to-plane)")->capture_default_str();
  cmd->add_flag("--icp-everywhere", o->icp_everywhere, "Run ICP at every grid pose before the coarse pass");
  cmd->add_option("--seed", o->seed, "Seed of the objects' Poisson levels")->capture_default_str();
  cmd->callback([o] { runPropose(*o); });
}

}  // namespace rescan::cli
