// No confident answer from the wrong mechanism (docs/identification.md, "When the answer is not
// about the split"): identify refuses a log nobody gave a mechanism for, and states an impossible
// split or mass, or a model that does not explain the data, before its verdict.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace delta {
namespace {

using test::Result;
using test::run;
using test::scratch;
using test::slurp;
using Json = nlohmann::json;
namespace fs = std::filesystem;

const std::string kRigidLog = (test::kSourceDir / "tests/data/identify/rigid.csv").string();
const std::string kRigidConfig = (test::kSourceDir / "data/identify-rigid.json").string();

TEST(IdentifyTrust, ALogWithNoMechanismAnywhereIsRefusedUnlessTheDefaultIsAskedFor) {
  const fs::path dir = scratch("trust_no_mechanism");
  Result r = run("identify " + kRigidLog + " --out " + (dir / "r.json").string(), dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("rigid.csv: no mechanism to fit it with: no --config, and no config.json or summary.json beside the log; "
                       "give the device's config (--config DEVICE.json), or --default-mechanism"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
  EXPECT_FALSE(fs::exists(dir / "r.json"));
  r = run("identify " + kRigidLog + " -q --default-mechanism --out " + (dir / "r.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const Json report = Json::parse(slurp(dir / "r.json"));
  EXPECT_NE(report["statements"][0].get<std::string>().find("--default-mechanism: the regressor and the split test assume"),
            std::string::npos);
}

TEST(IdentifyTrust, AnImpossibleSplitIsSaidToBeOneNotAFindingAboutTwoThirds) {
  // The rigid plant's log fitted with rods ten times heavier than its own: the split leaves [0, 1].
  const fs::path dir = scratch("trust_impossible");
  const Result r = run("identify " + kRigidLog + " --config " + kRigidConfig + " --set plant.masses.long_rod=0.3 --out " +
                           (dir / "r.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const Json split = Json::parse(slurp(dir / "r.json"))["rod_split"];
  EXPECT_EQ(split["joint"]["verdict"], "impossible");
  EXPECT_GT(split["joint"]["ci95"][0].get<double>(), 1.0);
  EXPECT_EQ(split["verdict"], "impossible");
  ASSERT_FALSE(split["doubts"].empty());
  const std::string statement = split["statement"];
  EXPECT_EQ(statement.rfind("Not a finding about the paper's rod split: ", 0), 0u) << statement;
  EXPECT_EQ(statement.find("reject"), std::string::npos) << statement;
  EXPECT_NE(r.out.find("is outside [0, 1], where a rod's mass split must be"), std::string::npos) << r.out;
  // On the console the doubts come before any estimate.
  EXPECT_LT(r.out.find("DOUBT: "), r.out.find("m_e = ")) << r.out;
}

TEST(IdentifyTrust, AModelThatDoesNotExplainTheDataIsSaidFirst) {
  const fs::path dir = scratch("trust_misfit");
  // The wrong mechanism (rods 0.30 m, the log's are 0.24351 m): the lumped fit still explains the
  // torque (2.6 %), the split would be "rejected", but the rigid-body model misses 34.6 %.
  Result r = run("identify " + kRigidLog + " --config " + kRigidConfig + " --set geometry.rod_length=0.3 --out " +
                     (dir / "g.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  Json split = Json::parse(slurp(dir / "g.json"))["rod_split"];
  ASSERT_EQ(split["doubts"].size(), 1u) << split.dump(1);
  EXPECT_NE(split["doubts"][0].get<std::string>().find("the rigid-body model of the mechanism given misses 34.6 % of the torque rms"),
            std::string::npos) << split["doubts"];
  EXPECT_EQ(split["statement"].get<std::string>().rfind("Not a finding about the paper's rod split: the rigid-body model", 0), 0u);
  // Torque columns of two joints swapped: no lumped model explains it.
  std::string text = slurp(kRigidLog);
  const std::size_t end = text.find('\n');
  std::string header = text.substr(0, end);
  header.replace(header.find("tau1"), 4, "tauX").replace(header.find("tau2"), 4, "tau1").replace(header.find("tauX"), 4, "tau2");
  test::write(dir, "swapped.csv", header + text.substr(end));
  r = run("identify " + (dir / "swapped.csv").string() + " -q --config " + kRigidConfig + " --out " + (dir / "s.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  split = Json::parse(slurp(dir / "s.json"))["rod_split"];
  ASSERT_FALSE(split["doubts"].empty());
  EXPECT_NE(split["doubts"][0].get<std::string>().find("the lumped model leaves"), std::string::npos) << split["doubts"];
  EXPECT_NE(split["doubts"][0].get<std::string>().find("unexplained even with every parameter free"), std::string::npos);
  // The shipped logs with their own configs raise no doubt (the reference reports check all 16 cases).
  for (const auto& [log, config] : {std::pair{"rigid.csv", "identify-rigid.json"}, std::pair{"lumped-0.60.csv", "identify-lumped-0.60.json"},
                                    std::pair{"lumped-paper.csv", "identify-lumped-paper.json"}}) {
    r = run("identify " + (test::kSourceDir / "tests/data/identify" / log).string() + " -q --config " +
                (test::kSourceDir / "data" / config).string() + " --out " + (dir / "ok.json").string(), dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(Json::parse(slurp(dir / "ok.json"))["rod_split"]["doubts"].empty()) << log;
  }
}

}  // namespace
}  // namespace delta
