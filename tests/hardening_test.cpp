// What an adversarial user tries: inputs that are not files, that never end, that are binary or
// huge; each must give one line and exit 2 at once, reading little and writing nothing.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "delta/io/csv.hpp"

namespace delta {
namespace {

using namespace delta::test;

TEST(Hardening, AFifoWithNoWriterIsRefusedWithoutBlocking) {
  const fs::path dir = scratch("hardening_fifo");
  const fs::path fifo = dir / "pipe.json";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{"validate", fifo.string()}, {"identify", fifo.string(), "--out", (dir / "r.json").string()},
        {"run", kPaper, "--set", "trajectory={\"type\":\"csv\",\"file\":\"" + fifo.string() + "\"}", "--out", (dir / "o").string()}}) {
    Spawned process(arguments, dir, "p");
    bool exited = eventually([&] { return waitpid(process.pid(), nullptr, WNOHANG) != 0; }, std::chrono::milliseconds(10000));
    ASSERT_TRUE(exited) << arguments[0] << " blocked on a FIFO";
    EXPECT_NE(slurp(dir / "p.err").find("pipe.json: is a FIFO (a named pipe), expected a regular file"), std::string::npos)
        << arguments[0] << ": " << slurp(dir / "p.err");
  }
  EXPECT_FALSE(fs::exists(dir / "o"));
  EXPECT_FALSE(fs::exists(dir / "r.json"));
}

TEST(Hardening, AHugeSparseFileOrAnEndlessLineFailsAtItsFirstLine) {
  const fs::path dir = scratch("hardening_sparse");
  // 2 GB of NUL bytes that take no space on disk.
  const fs::path sparse = dir / "sparse.csv";
  { std::ofstream(sparse) << ""; }
  fs::resize_file(sparse, std::uintmax_t{2} << 30);
  const Result nul = run("identify " + sparse.string() + " --out " + (dir / "r.json").string(), dir);
  EXPECT_EQ(nul.exit_code, 2);
  EXPECT_NE(nul.err.find("sparse.csv:1: a NUL byte (binary data, not CSV text)"), std::string::npos) << nul.err;

  std::string header = "t,theta1,theta2,theta3,tau1,tau2,tau3\n";
  write(dir, "long.csv", header + std::string(1100 * 1024, '1') + "\n");
  const Result long_line = run("identify " + (dir / "long.csv").string() + " --out " + (dir / "r.json").string(), dir);
  EXPECT_EQ(long_line.exit_code, 2);
  EXPECT_NE(long_line.err.find("long.csv:2: a line longer than 1024 KiB"), std::string::npos) << long_line.err;
  EXPECT_FALSE(fs::exists(dir / "r.json"));

  // A config of 65 MiB (sparse) is refused by its size, before it is parsed.
  const fs::path big = dir / "big.json";
  { std::ofstream(big) << "{"; }
  fs::resize_file(big, std::uintmax_t{65} << 20);
  const Result too_big = run("validate " + big.string(), dir);
  EXPECT_EQ(too_big.exit_code, 2);
  EXPECT_NE(too_big.err.find("big.json: larger than 64 MiB"), std::string::npos) << too_big.err;
}

// Logged derivative columns that do not belong to the angles (constant theta, constant ddtheta)
// would give a confident fit: a warning and the report's derivatives.check say so.
TEST(Hardening, LoggedDerivativesThatAreNotThetasAreFlagged) {
  const fs::path dir = scratch("hardening_derivatives");
  const std::string log = (kSourceDir / "tests/bad_inputs/logs/derivatives-not-of-theta.csv").string();
  const Result r = run("identify " + log + " -q --default-mechanism --out " + (dir / "r.json").string(), dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("delta-sim identify: warning: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ddtheta differs by 5 rad/s^2 rms"), std::string::npos) << r.err;
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "r.json"));
  EXPECT_EQ(report["derivatives"]["check"]["agree"], false);
  EXPECT_NEAR(report["derivatives"]["check"]["rms_difference"][1].get<double>(), 5.0, 1e-6);
  bool stated = false;
  for (const auto& line : report["statements"]) stated = stated || line.get<std::string>().find("disagree") != std::string::npos;
  EXPECT_TRUE(stated);
  // A log made by the simulator agrees with itself: no warning.
  const Result golden = run("identify " + (kSourceDir / "tests/data/identify/rigid.csv").string() + " -q --config " +
                                (kSourceDir / "data/identify-rigid.json").string() + " --out " +
                                (dir / "g.json").string(), dir);
  EXPECT_EQ(golden.exit_code, 0);
  EXPECT_EQ(golden.err, "");
  EXPECT_EQ(nlohmann::json::parse(slurp(dir / "g.json"))["derivatives"]["check"]["agree"], true);
}

// Released from theta = (0.3, -0.2, 0.1) rad with no torque, the arms fall through a parallel
// singularity between t = 0.341 and 0.342 s. One RK4 step per 1 ms tick steps across it (the
// measure |det A|/L^3 is 0.0072 at 0.341 s and 0.020 at 0.342 s); the run must stop at 0.341 s
// as a parallel singularity, as ten substeps do, not log non-physical motion and "diverge" later.
TEST(Hardening, AParallelSingularityCrossedBetweenTicksStopsTheRunAtTheLastRegularTick) {
  const fs::path dir = scratch("hardening_crossing");
  const std::string release = "run " + kPaper + " -q --set controller.type=none --set duration=0.5 " +
                              "--set initial.theta_deg=[17.188733853924695,-11.459155902616466,5.729577951308232]";
  for (const std::string substeps : {"1", "10"}) {
    const fs::path out = dir / ("substeps-" + substeps);
    const Result r = run(release + " --set plant.integrator.substeps=" + substeps + " --out " + out.string(), dir);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find("t = 0.341 s: "), std::string::npos) << substeps << ": " << r.err;
    EXPECT_NE(r.err.find("parallel singularity"), std::string::npos) << substeps << ": " << r.err;
    const CsvTable log = read_csv(out / "log.csv", {"t", "dtheta1", "dtheta2", "dtheta3"});
    EXPECT_NEAR(log.column("t").back(), 0.341, 1e-9) << substeps;
    double fastest = 0;
    for (const char* column : {"dtheta1", "dtheta2", "dtheta3"}) {
      for (double v : log.column(column)) fastest = std::max(fastest, std::abs(v));
    }
    EXPECT_LT(fastest, 20.0) << substeps << ": the log holds non-physical motion";  // 15 rad/s at most before
    const nlohmann::json summary = nlohmann::json::parse(slurp(out / "summary.json"));
    EXPECT_NEAR(summary["simulated_time"].get<double>(), 0.341, 1e-9);
  }
}

// A plant that starts at rest moves as t^n (n >= 3) over its first tick, which the trapezoid rule
// of the between-ticks check misses by (n - 2)/(2n) of the distance at any period: that first
// tick is judged by |det A| alone. Before, `run data/impedance.json --set controller.period=0.01`
// stopped at t = 0 as "a parallel singularity (|det A|/L^3 = 0.937 here ...)", a pose far from one.
TEST(Hardening, ARestStartIsNotTakenForASingularityAtAnyPeriodOnAnyPlant) {
  const fs::path dir = scratch("hardening_rest_start");
  const std::string impedance = (kSourceDir / "data/impedance.json").string();
  const std::string cable = (kSourceDir / "data/cable.json").string();
  const std::vector<std::pair<std::string, std::string>> plants{
      {"rigid", impedance + " --set plant.model=rigid"},
      {"lumped", impedance + " --set plant.model=lumped"},
      {"cable", cable}};
  for (const auto& [name, config] : plants) {
    for (const char* period : {"0.001", "0.005", "0.01"}) {
      const Result r = run("run " + config + " -q --set duration=0.1 --set metrics.settle_time=0.05 --set controller.period=" + period +
                               " --out " + (dir / (name + "-" + period)).string(),
                           dir);
      EXPECT_EQ(r.err.find("parallel singularity"), std::string::npos) << name << " at " << period << " s: " << r.err;
    }
  }
}

// A handle that vibrates is not at a singularity: the shipped push plus 1 mm sin(2 pi f t) along
// the wall's normal from t = 0.7 s, at 20 substeps, for walls of K = 0, 2000, 6000 N/m, B = 0 and 2
// N*s/m, f = 90 to 300 Hz. Before, the between-ticks check stopped such runs near the velocity
// reversals with "reached a parallel singularity ... |det A|/L^3 = 0.92".
TEST(Hardening, AVibratingHandleFarFromASingularityIsNotStoppedAsOne) {
  const fs::path dir = scratch("hardening_vibration");
  const std::string wall = (kSourceDir / "data/wall.json").string();
  ASSERT_EQ(run("run " + wall + " -q --out " + (dir / "push").string(), dir).exit_code, 0);
  const CsvTable push = read_csv(dir / "push/log.csv", {"t", "x_d", "y_d", "z_d"});
  for (const double frequency : {90.0, 100.0, 300.0}) {
    std::ostringstream csv;
    csv.precision(17);
    csv << "t,x,y,z\n";
    for (std::size_t row = 0; row < push.rows(); ++row) {
      const double t = push.column("t")[row];
      const double shake = t >= 0.7 ? 1e-3 * std::sin(2 * M_PI * frequency * t) : 0.0;
      csv << t << "," << push.column("x_d")[row] + shake << "," << push.column("y_d")[row] << "," << push.column("z_d")[row] << "\n";
    }
    const fs::path trajectory = write(dir, "shake.csv", csv.str());
    for (const char* stiffness : {"0", "2000", "6000"}) {
      for (const char* damping : {"0", "2"}) {
        const std::string what = std::to_string(frequency) + " Hz, K = " + stiffness + ", B = " + damping;
        const Result r = run("run " + wall + " -q --set 'trajectory={\"type\":\"csv\",\"file\":\"" + trajectory.string() +
                                 "\"}' --set plant.integrator.substeps=20 --set controller.wall.stiffness=" + stiffness +
                                 " --set controller.wall.damping=" + damping + " --out " + (dir / "run").string(),
                             dir);
        EXPECT_EQ(r.err.find("parallel singularity"), std::string::npos) << what << ": " << r.err;
        EXPECT_EQ(r.exit_code, 0) << what << ": " << r.err;
      }
    }
  }
}

// Messages a person reads: a 100 KB value is not echoed whole; durations and speed at a glance.
TEST(Hardening, MessagesAreReadableAtAGlance) {
  const fs::path dir = scratch("hardening_messages");
  const Result echoed = run("validate " + kPaper + " --set controller.type=" + std::string(100000, 'a'), dir);
  EXPECT_EQ(echoed.exit_code, 2);
  EXPECT_LT(echoed.err.size(), 400u) << echoed.err.substr(0, 400);
  EXPECT_NE(echoed.err.find("aaaa..."), std::string::npos) << echoed.err.substr(0, 400);

  const Result long_run = run("run " + kPaper + " --set duration=200 --set output.decimation=100 --out " + (dir / "out").string(), dir);
  ASSERT_EQ(long_run.exit_code, 0) << long_run.err;
  EXPECT_NE(long_run.out.find("delta-sim run: ok, 200 s (3 min 20 s) simulated in "), std::string::npos) << long_run.out;
  EXPECT_NE(long_run.out.find("x real time)"), std::string::npos) << long_run.out;
  EXPECT_EQ(long_run.out.find("e+0"), std::string::npos) << long_run.out;
}

TEST(Hardening, SlipsOfUnitAreWarnedOfBeforeTheRun) {
  const fs::path dir = scratch("hardening_plausible");
  const std::string cable = (kSourceDir / "data/cable.json").string();
  // A free length in mm written as m, a hand's mass in g written as kg: warned of, named, with the value meant.
  const Result slips = run("validate " + cable + " --set plant.transmission.cable.free_length=40 --set plant.hand.mass=100", dir);
  EXPECT_NE(slips.err.find("plant.transmission.cable.free_length = 40 m is far outside a haptic device's range (up to 2 m); "
                           "millimetres written as metres? then write 0.04"),
            std::string::npos)
      << slips.err;
  EXPECT_NE(slips.err.find("plant.hand.mass = 100 kg is far outside"), std::string::npos) << slips.err;
  // A stiff cable that can still be run: warned of with the time it will take, before it starts.
  const Result stiff = run("validate " + cable + " --set plant.transmission.cable=null --set plant.transmission.stiffness=3e7", dir);
  EXPECT_EQ(stiff.exit_code, 0) << stiff.err;
  EXPECT_NE(stiff.err.find("plant.transmission.stiffness: the cable's fastest mode, 3.442e+04 Hz, needs 1082 RK4 substeps a tick"),
            std::string::npos)
      << stiff.err;
  EXPECT_NE(stiff.err.find("expected wall time about"), std::string::npos) << stiff.err;
  EXPECT_EQ(run("validate " + cable, dir).err, "") << "the shipped cable (23 substeps) is not warned of";
}

TEST(Hardening, PlotKeepsGnuplotsChatterToItselfWhenItWorks) {
  // data/impedance.json's y and z never move: gnuplot would warn of empty ranges; the figures give
  // such channels a range of their own, and what gnuplot says of a script that worked is not shown.
  const fs::path dir = scratch("hardening_gnuplot_chatter");
  ASSERT_EQ(run("run " + (kSourceDir / "data/impedance.json").string() + " --set duration=1 -q --out " + (dir / "run").string(), dir)
                .exit_code, 0);
  const Result plot = run("plot " + (dir / "run").string() + " -q --out " + (dir / "figures").string(), dir);
  EXPECT_EQ(plot.exit_code, 0) << plot.err;
  EXPECT_EQ(plot.err, "");
  EXPECT_TRUE(fs::exists(dir / "figures/fig9-contact.png"));
}

}  // namespace
}  // namespace delta
