// The `rescan` executable as a user meets it: exit codes, one-line errors, tables and JSON.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "engine/io/ply.h"
#include "engine/store/model_store.h"
#include "tests/cli/cli_support.h"
#include "tests/support/fixtures.h"

using namespace rescan;
using cli_support::CmdResult;
using cli_support::lines;
using cli_support::rescanCmd;


namespace {

// Every subcommand engine/cli/main.cpp registers (and README "Commands" documents), in one list.
const std::vector<std::string> kCommands = {"info",  "init",   "eval", "export-eval", "baseline", "step",    "run",  "track",
                                            "batch", "report", "demo", "ablate",      "synth",    "propose", "render"};

// The command names in the SUBCOMMANDS section of `rescan --help` (each entry's first word).
std::set<std::string> listedCommands(const std::string& help) {
  std::set<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool section = false;
  while (std::getline(in, line)) {
    if (line.rfind("SUBCOMMANDS", 0) == 0 || line.rfind("Subcommands", 0) == 0) {
      section = true;
      continue;
    }
    if (!section) continue;
    if (line.empty() || line[0] != ' ') break;  // the section ends at its first unindented line
    std::istringstream words(line);
    std::string name;
    if (words >> name) names.insert(name);
  }
  return names;
}

}  // namespace

TEST(Cli, HelpListsCommands) {
  const auto dir = fixtures::freshDir();
  const CmdResult r = rescanCmd("--help", dir);
  EXPECT_EQ(r.code, 0);
  // Every command is listed, and nothing else: a command added to the CLI must be added to kCommands.
  const std::set<std::string> want(kCommands.begin(), kCommands.end());
  EXPECT_EQ(listedCommands(r.out), want) << r.out;
  // Every name is a real command with its own help.
  for (const std::string& c : kCommands) {
    const CmdResult h = rescanCmd(c + " --help", dir);
    EXPECT_EQ(h.code, 0) << c << ": " << h.err;
    EXPECT_NE(h.out.find(c), std::string::npos) << c << ": " << h.out;
  }
}

TEST(Cli, UnknownCommandIsUsageError) {
  const auto dir = fixtures::freshDir();
  const CmdResult r = rescanCmd("frobnicate", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
}

TEST(Cli, InfoTableAndJson) {
  const auto dir = fixtures::freshDir();
  const auto ply = dir / "room.ply";
  io::writePly(ply.string(), fixtures::segmentedRoom(0.1f));
  const CmdResult table = rescanCmd("info " + ply.string(), dir);
  ASSERT_EQ(table.code, 0) << table.err;
  EXPECT_NE(table.out.find("chair"), std::string::npos);
  EXPECT_NE(table.out.find("instances (8"), std::string::npos) << table.out;

  const CmdResult json = rescanCmd("info --json " + ply.string(), dir);
  ASSERT_EQ(json.code, 0) << json.err;
  const auto j = nlohmann::json::parse(json.out);
  EXPECT_EQ(j["points"].get<std::size_t>(), fixtures::segmentedRoom(0.1f).size());
  EXPECT_EQ(j["instances"].size(), 8u);
  EXPECT_EQ(j["format"], "binary_little_endian");
}

TEST(Cli, BadInputIsOneLineNamingTheFile) {
  const auto dir = fixtures::freshDir();
  const auto bad = dir / "truncated.ply";
  std::string bytes = io::serializePly(fixtures::randomCloud(100, 1));
  bytes.resize(bytes.size() - 17);
  std::ofstream(bad, std::ios::binary) << bytes;
  const CmdResult r = rescanCmd("info " + bad.string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("truncated.ply"), std::string::npos) << r.err;

  const CmdResult missing = rescanCmd("info " + (dir / "nope.ply").string(), dir);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("nope.ply"), std::string::npos);
}

TEST(Cli, InitWritesALoadableModel) {
  const auto dir = fixtures::freshDir();
  const auto ply = dir / "scan_0.ply";
  io::writePly(ply.string(), fixtures::segmentedRoom(0.1f));
  const CmdResult r = rescanCmd("init " + ply.string() + " --out " + (dir / "model").string(), dir);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("objects     8 (3 dynamic, 5 static)"), std::string::npos) << r.out;
  const TemporalModel m = store::loadModel(dir / "model");
  EXPECT_EQ(m.objects.size(), 8u);
  ASSERT_EQ(m.arrangements.size(), 1u);
  EXPECT_EQ(m.arrangements[0].placements.size(), 8u);
}

TEST(Cli, InitRejectsUnlabelledScan) {
  const auto dir = fixtures::freshDir();
  const auto ply = dir / "plain.ply";
  PointCloud c = fixtures::randomCloud(50, 2);
  c.class_id.clear();
  c.instance_id.clear();
  io::PlyWriteParams wp;
  wp.reference_layout = false;
  io::writePly(ply.string(), c, wp);
  const CmdResult r = rescanCmd("init " + ply.string() + " --out " + (dir / "model").string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("plain.ply"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "model"));
}
