// The command-line program as a user meets it: exit status and messages of every error path,
// help and version, and the theory command's outputs.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sys/stat.h>
#include <thread>
#include <fstream>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "granmix/io/h5.hpp"
#include "granmix_test_paths.hpp"

namespace {
struct Result {
  int status;
  std::string out;  // stdout and stderr together
};

/// `prefix`: a command that runs granmix (e.g. coreutils' timeout), "" for none.
Result run(const std::string& args, bool with_stderr = true, const std::string& prefix = "") {
  const std::string cmd =
      prefix + std::string(GRANMIX_BINARY_DIR) + "/bin/granmix " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  Result r{-1, ""};
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string write_scene(const std::string& name, const std::string& text) {
  const std::string path = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_" + name + ".toml";
  std::ofstream(path) << text;
  return path;
}

const char* kScene = R"(
[mixture]
x1 = 0.1
mass_ratio = 4.0
phi = 0.2
alpha = 0.8
[box]
L_over_sigma12 = 8.0
)";
}  // namespace

TEST(Cli, VersionAndHelp) {
  auto r = run("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("granmix"), std::string::npos);
  r = run("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("theory"), std::string::npos);
  EXPECT_NE(r.out.find("scene"), std::string::npos);
  r = run("theory --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--sweep"), std::string::npos);
  r = run("scene check --help");
  EXPECT_EQ(r.status, 0);
}

TEST(Cli, BadArgumentsExit2) {
  EXPECT_EQ(run("no-such-command").status, 2);
  EXPECT_EQ(run("theory --phi abc").status, 2);
}

TEST(Cli, SceneCheckPrintsDerived) {
  const auto r = run("scene check " + write_scene("ok", kScene));
  ASSERT_EQ(r.status, 0) << r.out;
  // n sigma12^3 = 6*0.2/pi = 0.381972 (equal sizes), N = round(0.381972 * 512) = 196 (195.57),
  // N_1 = round(19.6) by largest remainder = 20 (19.6 -> 19 + remainder .6 > .4 of species 2), N_2 = 176.
  EXPECT_NE(r.out.find("# N                     196"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# N_1                   20"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# N_2                   176"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("phi (realised)"), std::string::npos);
  EXPECT_NE(r.out.find("L_vortex/sigma12      10.5257"), std::string::npos) << r.out;
}

TEST(Cli, SceneCheckBoxInUnitsOfLvortex) {
  // L = 0.5 L_vortex = 0.5 * 10.52578 sigma12 (theory.md key point) = 5.26289.
  std::string text = kScene;
  text.replace(text.find("L_over_sigma12 = 8.0"), 20, "L_over_L_vortex = 0.5");
  const auto r = run("scene check " + write_scene("ok2", text));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("# L/sigma12             5.2628"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# L/L_vortex            0.5"), std::string::npos) << r.out;
  const auto s = run("scene check " + write_scene("ok3", kScene) + " --set box.L_over_sigma12=big");
  EXPECT_EQ(s.status, 2);  // a string where a number is expected
  EXPECT_NE(s.out.find("box.L_over_sigma12 must be a number"), std::string::npos) << s.out;
  // a box too small, given in units of L_vortex: the message names that key and value first
  // (it named only box.L_over_sigma12, which was not set; a helper's probe)
  const auto t = run("scene check " + write_scene("ok2", text) + " --set box.L_over_L_vortex=0.1");
  EXPECT_EQ(t.status, 2);
  EXPECT_NE(t.out.find("error: box.L_over_L_vortex = 0.1 (L/sigma12 = 1.05"), std::string::npos) << t.out;
}

// `scene keys` states each key's whole allowed range, the one its check enforces (before
// 2026-12-22 it listed run.threads as ">= 0" and run.cpp as "> 0", while the checks refused 5000
// threads and 1e10 cpp naming "[0, 4096]" and "(0, 1e9]"; a helper's probe). For each key with
// an upper bound: the range the check names for a value beyond it is in the key's listing line.
TEST(Cli, SceneKeysListTheRangesTheChecksEnforce) {
  const auto keys = run("scene keys");
  ASSERT_EQ(keys.status, 0);
  const std::string scene = write_scene("keys_range", kScene);
  struct Case {
    const char *section, *key, *value;
  } cases[] = {{"run", "cpp", "1e10"},           {"run", "equilibrate_cpp", "1e10"}, {"run", "sample_every_cpp", "1e10"},
               {"run", "skip_cpp", "1e10"},      {"run", "threads", "5000"},         {"run", "replicates", "200000"},
               {"analysis", "modes_every_cpp", "1e10"}, {"analysis", "window_cpp", "1e10"},
               {"output", "snapshots_every_cpp", "1e10"}, {"engine", "overlap", "1"}, {"engine", "skin", "3"},
               {"engine", "steps_per_contact", "1000000"}, {"engine", "tc", "1"}, {"analysis", "shells", "17"}};
  for (const auto& c : cases) {
    const auto r = run("scene check " + scene + " --set " + c.section + "." + c.key + "=" + c.value);
    EXPECT_EQ(r.status, 2) << c.key << "\n" << r.out;
    const auto at = r.out.find("allowed range ");
    ASSERT_NE(at, std::string::npos) << c.key << "\n" << r.out;
    const auto open = at + 14, close = r.out.find_first_of(")]", open);
    ASSERT_NE(close, std::string::npos) << r.out;
    const std::string range = r.out.substr(open, close + 1 - open);
    // the key's line of the listing, in its section
    const auto sec = keys.out.find(std::string("[") + c.section + "]");
    ASSERT_NE(sec, std::string::npos) << c.section;
    const auto line_at = keys.out.find("\n  " + std::string(c.key) + " ", sec);
    ASSERT_NE(line_at, std::string::npos) << c.key;
    const std::string line = keys.out.substr(line_at + 1, keys.out.find('\n', line_at + 1) - line_at - 1);
    EXPECT_NE(line.find(range), std::string::npos) << c.section << "." << c.key << ": the check names " << range
                                                   << ", the listing says: " << line;
  }
}

TEST(Cli, SceneErrorsExit2WithMessage) {
  const std::string f = write_scene("err", kScene);
  struct Case {
    std::string sets, expect;
  } cases[] = {
      {"--set mixture.alpha=1.2", "mixture.alpha = 1.2 is outside the allowed range (0, 1]"},
      {"--set mixture.phi=0.64", "mixture.phi = 0.64 is outside the allowed range [1e-100, 0.64)"},
      {"--set mixture.mass_ratio=1e308", "mixture.mass_ratio = 1e+308 is outside the allowed range [1e-100, 1e100]"},
      {"--set mixture.x1=1", "mixture.x1 = 1 is outside the allowed range (0, 1)"},
      {"--set mixture.mass_ratio=-1", "mixture.mass_ratio = -1"},
      {"--set engine.knd=soft", "did you mean engine.kind?"},
      {"--set run.cpp=true", "run.cpp must be a number"},
      {"--set box.L_over_sigma12=0.5", "at least 2 are required"},
  };
  for (const auto& c : cases) {
    const auto r = run("scene check " + f + " " + c.sets);
    EXPECT_EQ(r.status, 2) << c.sets << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.sets << "\n" << r.out;
    EXPECT_EQ(r.out.find("terminate"), std::string::npos);  // never a crash
  }
  // General-form errors (fractions, diameters, masses) and an unknown section, from files.
  const std::string general = "[mixture]\nmasses = [1.0, 2.0]\ndiameters = [1.0, 1.0]\nfractions = [0.5, 0.6]\n"
                              "alpha = 0.9\nphi = 0.1\n[box]\nN = 100\n";
  auto sub = [](std::string t, const std::string& from, const std::string& to) {
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  const std::string ok_fractions = sub(general, "[0.5, 0.6]", "[0.5, 0.5]");
  struct FileCase {
    std::string text, expect;
  } files[] = {
      {general, "mixture.fractions sum to 1.1"},
      {sub(ok_fractions, "diameters = [1.0, 1.0]", "diameters = [1.0, 0.0]"),
       "mixture.diameters[1] = 0 is outside the allowed range [1e-100, 1e100]"},
      {sub(ok_fractions, "masses = [1.0, 2.0]", "masses = [-1.0, 2.0]"),
       "mixture.masses[0] = -1 is outside the allowed range [1e-100, 1e100]"},
      {std::string(kScene) + "[enigne]\nkind = \"soft\"\n", "unknown section [enigne] (did you mean [engine]?)"},
      {std::string(kScene) + "[run]\nseed = -4\n", "run.seed = -4 is outside the allowed range"},
      {std::string(kScene) + "[engine]\nsteps_per_contact = 4\n", "engine.steps_per_contact = 4 is outside the allowed range [10, 100000]"},
  };
  int k = 0;
  for (const auto& c : files) {
    const auto r = run("scene check " + write_scene("errfile" + std::to_string(k++), c.text));
    EXPECT_EQ(r.status, 2) << c.expect << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.expect << "\n" << r.out;
  }
  const auto r = run("scene check /nonexistent/scene.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("cannot be read"), std::string::npos);
  const auto dir = run("scene check /tmp");  // a folder, which opens as an empty stream
  EXPECT_EQ(dir.status, 2);
  EXPECT_NE(dir.out.find("/tmp is a folder"), std::string::npos) << dir.out;
  const auto bad = run("scene check " + write_scene("bad", "[mixture]\nx1 = 0.1\nphi = [0.2\n"));
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.out.find(":3:"), std::string::npos) << bad.out;  // line 3 of the file
}

// A scene file is read up to 16 MiB: /dev/zero as the scene was read without end, its memory
// growing until the process was killed (here coreutils' timeout would report 124).
TEST(Cli, EndlessSceneFileIsRefused) {
  const auto r = run("scene check /dev/zero", true, "timeout 60 ");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("scene file /dev/zero is larger than 16 MiB"), std::string::npos) << r.out;
}

TEST(Cli, TheoryJsonKeys) {
  const auto r = run("theory --x1 0.1 --mass-ratio 4 --size-ratio 1 --phi 0.2 --alpha 0.8 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* key : {"chi11", "chi12", "chi22", "T1_over_T2", "zeta0_star", "eta_star", "kappa_star", "p_over_nT",
                          "kc_perp", "L_vortex_over_sigma12"})
    EXPECT_NE(r.out.find(std::string("\"") + key + "\": "), std::string::npos) << key;
  EXPECT_NE(r.out.find("\"L_vortex_over_sigma12\": 10.5257"), std::string::npos) << r.out;
}

TEST(Cli, TheoryFromSceneEqualsFlags) {
  const auto a = run("theory " + write_scene("th", kScene) + " --json");
  const auto b = run("theory --x1 0.1 --mass-ratio 4 --phi 0.2 --alpha 0.8 --json");
  ASSERT_EQ(a.status, 0) << a.out;
  EXPECT_EQ(a.out, b.out);
}

TEST(Cli, TheoryElasticIsInfinite) {
  const auto r = run("theory --x1 0.5 --phi 0.1 --alpha 1 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("\"L_vortex_over_sigma12\": null"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"L_vortex_infinite\": true"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos);  // never a NaN
}

TEST(Cli, TheoryBadInput) {
  auto r = run("theory --x1 0.1 --phi 0.7 --alpha 0.8");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("mixture.phi = 0.7"), std::string::npos) << r.out;
  r = run("theory --x1 0.1 --phi 0.2 --alpha 0");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("(0, 1]"), std::string::npos) << r.out;
  // an empty value is not read as 0 (CLI11 converts "" to 0: "mixture.phi = 0 is outside ...")
  r = run("theory --x1 0.1 --phi '' --alpha 0.8");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--phi"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("empty value is not a number"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("mixture.phi = 0"), std::string::npos) << r.out;
  r = run("theory --x1 0.1 --phi 0.2 --alpha 0.8 --sweep foo=1:2:1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("allowed: x1, mass-ratio"), std::string::npos) << r.out;
}

TEST(Cli, TheorySweepCsv) {
  const auto r = run("theory --x1 0.1 --size-ratio 1 --phi 0.2 --alpha 0.8 --sweep mass-ratio=1:10:1");
  ASSERT_EQ(r.status, 0) << r.out;
  int lines = 0;
  for (char c : r.out) lines += c == '\n';
  EXPECT_EQ(lines, 11);  // header + 10 rows
  EXPECT_EQ(r.out.rfind("mass-ratio,chi11,", 0), 0u);
  EXPECT_NE(r.out.find("\n4,"), std::string::npos);
}

// A sweep's last point is STOP itself, not START + k STEP with its round-off: alpha = 0.1:1:0.3
// summed to 0.9999999999999999, whose row read zeta0* = 1.2e-16 and L_vortex = 8e8 sigma; at
// alpha = 1 exactly the theory gives zeta0* = 0 and no vortex (inf).
TEST(Cli, TheorySweepEndsExactlyAtStop) {
  const auto r = run("theory --x1 0.5 --phi 0.1 --alpha 0.9 --sweep alpha=0.1:1.0:0.3", false);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto last = r.out.substr(r.out.rfind("\n", r.out.size() - 2) + 1);
  EXPECT_EQ(last.rfind("1,", 0), 0u) << last;
  EXPECT_NE(last.find(",0,"), std::string::npos) << last;        // zeta0* = 0 exactly
  EXPECT_NE(last.find(",inf,0\n"), std::string::npos) << last;  // L_vortex inf, cooling rate 0
}

// A sweep that leaves the allowed range is refused before any row is printed (no CSV header on
// stdout, status 2), naming the point; a STEP so small that the point count overflows a long
// (1e-300: the cast was undefined and printed a header with no rows, status 0) is refused too.
TEST(Cli, TheorySweepRefusedBeforeOutput) {
  auto r = run("theory --x1 0.5 --phi 0.1 --alpha 0.9 --sweep x1=0:1:0.25", false);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  r = run("theory --x1 0.5 --phi 0.1 --alpha 0.9 --sweep x1=0:1:0.25");
  EXPECT_NE(r.out.find("the point x1 = 0 is not allowed"), std::string::npos) << r.out;
  r = run("theory --x1 0.5 --phi 0.1 --alpha 0.9 --sweep phi=0.5:0.7:0.05", false);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  r = run("theory --x1 0.5 --phi 0.1 --alpha 0.9 --sweep phi=0.1:0.2:1e-300");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("more than 1e7 points"), std::string::npos) << r.out;
}

// ------------------------------------------------------------------------------- run / spectrum / modes
namespace {
const char* kRunScene = R"(
[mixture]
x1 = 0.1
mass_ratio = 4.0
phi = 0.2
alpha = 0.8
[box]
L_over_L_vortex = 0.8
[run]
cpp = 40
seed = 3
skip_cpp = 10
)";

bool has_key(const std::string& json, const std::string& key) {
  return json.find("\"" + key + "\": ") != std::string::npos;
}

/// The number after "key": in a one-line JSON object (NaN when absent or not a number).
double number_of(const std::string& json, const std::string& key) {
  const std::string k = "\"" + key + "\": ";
  const auto at = json.find(k);
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  const char* p = json.c_str() + at + k.size();
  char* end = nullptr;
  const double v = std::strtod(p, &end);
  return end == p ? std::numeric_limits<double>::quiet_NaN() : v;
}
}  // namespace

// A sweep of a mixture of three species has every species' columns (chi13, chi23, chi33, T3/T:
// before 2026-12-22 the CSV held only chi11, chi12, chi22 and T1/T2), each row equal to the
// single-point `theory --json` there; --json prints the sweep as a JSON array (it printed CSV).
TEST(Cli, TheorySweepOfThreeSpeciesHasEverySpecies) {
  const std::string scene = write_scene("sweep3", R"(
[mixture]
masses = [1.0, 2.0, 4.0]
diameters = [1.0, 1.5, 2.0]
fractions = [0.2, 0.3, 0.5]
alpha = 0.8
phi = 0.2
)");
  const auto r = run("theory " + scene + " --sweep phi=0.1:0.3:0.1", false);
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string header = r.out.substr(0, r.out.find('\n'));
  EXPECT_EQ(header, "phi,chi11,chi12,chi13,chi22,chi23,chi33,T1_over_T,T2_over_T,T3_over_T,T1_over_T2,zeta0_star,"
                    "eta_star,eta_kinetic_star,eta_collisional_star,kappa_star,p_over_nT,kc_perp,"
                    "L_vortex_over_sigma12,cooling_rate_per_cpp");
  // the row at phi = 0.2 against the single-point prediction (CSV at 12 digits)
  const auto one = run("theory " + scene + " --json", false);
  const auto row_at = r.out.find("\n0.2,");
  ASSERT_NE(row_at, std::string::npos) << r.out;
  std::vector<double> row;
  std::istringstream in(r.out.substr(row_at + 1, r.out.find('\n', row_at + 1) - row_at - 1));
  for (std::string cell; std::getline(in, cell, ',');) row.push_back(std::stod(cell));
  ASSERT_EQ(row.size(), 20u);
  EXPECT_NEAR(row[6], number_of(one.out, "chi33"), 1e-11 * row[6]);
  EXPECT_NEAR(row[19], number_of(one.out, "cooling_rate_per_cpp"), 1e-11 * row[19]);
  const auto j = run("theory " + scene + " --sweep phi=0.1:0.3:0.1 --json", false);
  ASSERT_EQ(j.status, 0) << j.out;
  EXPECT_EQ(j.out.rfind("[{\"phi\": 0.1", 0), 0u) << j.out;
  int objects = 0;
  for (std::size_t at = j.out.find("\"species\": 3"); at != std::string::npos; at = j.out.find("\"species\": 3", at + 1))
    ++objects;
  EXPECT_EQ(objects, 3) << j.out;
}

TEST(CliRun, EventJsonHasTheDocumentedKeys) {
  const auto r = run("run " + write_scene("run1", kRunScene) + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* k : {"engine", "N", "L_over_sigma12", "cpp", "tau", "collisions", "wall_seconds",
                        "collisions_per_second", "T1_over_T2", "cooling_rate_per_cpp", "collision_rate_over_enskog",
                        "vortex_unstable", "vortex_onset_cpp"})
    EXPECT_TRUE(has_key(r.out, k)) << k << "\n" << r.out;
  EXPECT_NE(r.out.find("\"engine\": \"event\""), std::string::npos);
  EXPECT_NE(r.out.find("\"cpp\": 40"), std::string::npos) << r.out;
  EXPECT_FALSE(has_key(r.out, "T1_over_T2_err"));  // one replicate: no standard error
}

TEST(CliRun, ReplicatesReportStandardErrors) {
  const auto r = run("run " + write_scene("run2", kRunScene) + " --json --replicates 3 --threads 2");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* k : {"T1_over_T2_err", "cooling_rate_per_cpp_err", "collision_rate_over_enskog_err"})
    EXPECT_TRUE(has_key(r.out, k)) << k;
  EXPECT_NE(r.out.find("\"replicates\": 3"), std::string::npos);
}

// With --replicates every figure is over all the replicates: where the runs ended (cpp, tau) and
// the soft engine's steps, time step and speed as means with their errors, its largest overlap as
// the largest over the runs. Before 2026-12-22 these were the first replicate's (tau of seed 3
// beside a mean collision count; an ensemble's "largest overlap" ~10 % below its largest). Each
// replicate is the run of its seed alone (Serial: the same trajectory to the bit), so the
// ensemble's figures are the single runs' mean and maximum to round-off: 1e-12 relative.
TEST(CliRun, EnsembleFiguresAreOverEveryReplicate) {
  const std::string scene = write_scene("run_ens", kRunScene);
  const std::string common = " --engine soft --set box.N=300 --set run.cpp=12 --set run.skip_cpp=2"
                             " --set analysis.vortex=false --json --quiet --kokkos-threads=1";
  const auto both = run("run " + scene + common + " --replicates 2 --threads 1", false);
  const auto a = run("run " + scene + common + " --set run.seed=3", false);
  const auto b = run("run " + scene + common + " --set run.seed=4", false);
  ASSERT_EQ(both.status, 0) << both.out;
  ASSERT_EQ(a.status, 0) << a.out;
  ASSERT_EQ(b.status, 0) << b.out;
  auto mean_of = [&](const char* k) { return 0.5 * (number_of(a.out, k) + number_of(b.out, k)); };
  for (const char* k : {"tau", "cpp", "steps", "dt", "collisions"}) {
    EXPECT_NEAR(number_of(both.out, k), mean_of(k), 1e-12 * std::abs(mean_of(k))) << k << "\n" << both.out;
    EXPECT_TRUE(has_key(both.out, std::string(k) + "_err")) << k;
  }
  EXPECT_NE(number_of(a.out, "tau"), number_of(b.out, "tau"));  // the seeds differ, so the mean is a test
  EXPECT_TRUE(has_key(both.out, "particle_steps_per_second_err"));
  const double largest = std::max(number_of(a.out, "max_overlap_over_sigma"), number_of(b.out, "max_overlap_over_sigma"));
  EXPECT_NEAR(number_of(both.out, "max_overlap_over_sigma"), largest, 1e-12 * largest) << both.out;
}

// A run that ends at skip_cpp has one sample after it: no fit of the cooling rate and no
// collision-rate interval. Those figures are null in the JSON and "n/a" in the table, never a
// made-up 0 (before 2026-12-22 they read 0, and T1/T2 read 1 with no sample at all).
TEST(CliRun, FiguresWithoutSamplesAfterSkipAreNull) {
  const std::string scene = write_scene("run_short", kRunScene);
  const auto r = run("run " + scene + " --json --set run.cpp=10 --set analysis.vortex=false");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* k : {"cooling_rate_per_cpp", "collision_rate_over_enskog"})
    EXPECT_NE(r.out.find("\"" + std::string(k) + "\": null"), std::string::npos) << k << "\n" << r.out;
  EXPECT_TRUE(std::isfinite(number_of(r.out, "T1_over_T2"))) << r.out;  // the sample at cpp = 10
  const auto t = run("run " + scene + " --set run.cpp=10 --set analysis.vortex=false");
  ASSERT_EQ(t.status, 0) << t.out;
  EXPECT_NE(t.out.find("n/a (ends by skip_cpp)"), std::string::npos) << t.out;
  // with two samples after skip_cpp the figures are there
  const auto u = run("run " + scene + " --json --set run.cpp=12 --set analysis.vortex=false");
  ASSERT_EQ(u.status, 0) << u.out;
  EXPECT_GT(number_of(u.out, "cooling_rate_per_cpp"), 0.0) << u.out;
  EXPECT_GT(number_of(u.out, "collision_rate_over_enskog"), 0.0) << u.out;
}

// Ctrl-C (SIGINT, sent here by coreutils' timeout after 3 s to a run of ~10^2 s; 3 s so that the
// run has started even on a loaded machine, where 1 s once failed in a parallel ctest): the run stops
// at its next record, writes the output of what was simulated and exits with 128 + 2 = 130; the
// file is complete (`granmix spectrum` reads it) and its summary names the stop.
TEST(CliRun, InterruptWritesTheOutputSoFar) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_interrupt.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("run_int", kRunScene) + " --out " + h5 +
                      " --quiet --set run.cpp=100000 --set box.N=2000", true, "timeout --preserve-status -s INT 3 ");
  EXPECT_EQ(r.status, 130) << r.out;
  EXPECT_NE(r.out.find("interrupted by SIGINT at "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(output written up to there)"), std::string::npos) << r.out;
  const auto s = run("spectrum " + h5 + " --json");
  EXPECT_EQ(s.status, 0) << s.out;
  // The last snapshot is the state where the run stopped, as the last sample is (the interrupt is
  // seen right after a sample, with no snapshot due there: before 2026-12-22 the file then held
  // only the snapshot at 0 cpp, and `spectrum` analysed the initial state).
  const auto sample_cpp = granmix::io::h5_read_doubles(h5, "/observables/cpp/value");
  const auto snap_cpp = granmix::io::h5_read_doubles(h5, "/particles/all/position/cpp");
  ASSERT_FALSE(sample_cpp.empty());
  ASSERT_FALSE(snap_cpp.empty());
  EXPECT_GT(sample_cpp.back(), 0.0);
  EXPECT_EQ(snap_cpp.back(), sample_cpp.back());
}

// A run interrupted while it equilibrated has no snapshot: its file still holds the scene and
// the summary with the error, and `spectrum` says why there is nothing to analyse (it named only
// the missing dataset).
TEST(CliRun, InterruptDuringEquilibrationIsExplainedBySpectrum) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_interrupt_eq.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("run_int_eq", kRunScene) + " --out " + h5 +
                         " --quiet --set run.equilibrate_cpp=1e6 --set box.N=2000",
                     true, "timeout --preserve-status -s INT 2 ");
  EXPECT_EQ(r.status, 130) << r.out;
  EXPECT_NE(r.out.find("of the elastic equilibration"), std::string::npos) << r.out;
  const auto s = run("spectrum " + h5);
  EXPECT_EQ(s.status, 2) << s.out;
  EXPECT_NE(s.out.find("the run stopped before it recorded one (replicate seed 3: interrupted by SIGINT"), std::string::npos)
      << s.out;
  std::remove(h5.c_str());
}

// An output file that cannot be written to the end (here a file-size limit, `ulimit -f 64` with
// SIGXFSZ ignored, so that writes fail with EFBIG as on a full disk with ENOSPC) stops the run with
// an error naming the file, the group and the system's reason (status 3). Before, the failed
// write left HDF5 objects open and HDF5's clean-up at exit crashed with SIGSEGV after the message
// (reproduced on a 64 KB tmpfs: "No space left on device", then status 139).
TEST(CliRun, OutputThatCannotBeWrittenIsAnErrorNotACrash) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_fsize.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("fsize", kRunScene) + " --quiet --set box.N=2000 --set run.cpp=30 --out " + h5,
                     true, "bash -c 'trap \"\" XFSZ; ulimit -f 64; exec \"$0\" \"$@\"' ");
  EXPECT_EQ(r.status, 3) << r.out;
  // the first operation past the limit fails: a dataset's write, or the flush after one (HDF5
  // caches writes; the message became the flush's when granmix/replicates was added before the
  // snapshots)
  EXPECT_TRUE(r.out.find("HDF5: cannot write dataset") != std::string::npos ||
              r.out.find("HDF5: cannot flush the output file") != std::string::npos)
      << r.out;
  // written to h5.partial-XXXXXX until complete: the message names it, and h5 itself is not made
  const auto at = r.out.find(h5 + ".partial-");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::string partial = r.out.substr(at, r.out.find(':', at) - at);
  EXPECT_NE(r.out.find("(File too large); the output file is incomplete"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(h5).good());
  std::remove(h5.c_str());
  EXPECT_EQ(std::remove(partial.c_str()), 0) << partial;  // kept, incomplete, under the name given
}

// An output path that leads to something other than a regular file (a pipe through /dev/stdout)
// is refused by name (it said "cannot be created in /proc/self/fd/ (check the folder exists and
// is writable)"; a helper's probe); a run replaces no system path.
TEST(CliRun, OutputThroughAPipeIsRefusedByName) {
  const auto r = run("run " + write_scene("pipe", kRunScene) + " --quiet --set run.cpp=5 --out /dev/stdout 2>&1 | cat", false);
  EXPECT_NE(r.out.find("output.file = \"/dev/stdout\" exists and is not a regular file"), std::string::npos) << r.out;
  struct stat ls {};
  ASSERT_EQ(lstat("/dev/stdout", &ls), 0);
  EXPECT_TRUE(S_ISLNK(ls.st_mode));  // still the system's link
}

// A run killed before its output is complete (SIGKILL here; a second Ctrl-C ends the process as
// abruptly) leaves an earlier output at the same path as it was: the new one is written to
// PATH.partial-XXXXXX and renamed at the end. Before 2026-12-22 the path was truncated at the start, and
// a valid earlier file became a 96-byte stub that neither h5ls nor `spectrum` could open.
TEST(CliRun, KilledRunLeavesTheEarlierOutputWhole) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_killed.h5";
  std::remove(h5.c_str());
  const std::string scene = write_scene("killed", kRunScene);
  ASSERT_EQ(run("run " + scene + " --quiet --set run.cpp=5 --out " + h5).status, 0);
  const double cpp = granmix::io::h5_read_attribute(h5, "/granmix/summary", "cpp");
  const auto k = run("run " + scene + " --quiet --set box.N=20000 --set run.cpp=1e5 --out " + h5, true,
                     "timeout -s KILL 1 ");
  EXPECT_EQ(k.status, 137) << k.out;  // killed by the signal (timeout reports 128 + 9)
  EXPECT_EQ(granmix::io::h5_read_attribute(h5, "/granmix/summary", "cpp"), cpp);  // the earlier file, whole
  EXPECT_EQ(run("spectrum " + h5).status, 0);
  std::remove(h5.c_str());
  for (const auto& e : std::filesystem::directory_iterator(GRANMIX_BINARY_DIR))  // the killed run's partial
    if (e.path().filename().string().rfind("tests_cli_killed.h5.partial-", 0) == 0) std::filesystem::remove(e.path());
}

// One request to stop can arrive twice (coreutils' timeout, as in the test above, signals the
// process and then its process group; batch systems may signal a job step and its processes).
// A second SIGINT 50 ms after the first, while the run writes its output (snapshots every 5 cpp:
// ~0.2 s of writing here), is the same request: the run still ends with its message and a
// readable file. Before, the handler was one-shot (SA_RESETHAND) and the copy killed the process
// mid-write whenever it came after the first had been handled (the test above failed so in a
// loaded CI run: status 130, no message, no readable file).
TEST(CliRun, DuplicateInterruptStillWritesTheOutput) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_interrupt2.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("run_int2", kRunScene) + " --out " + h5 +
                         " --quiet --set run.cpp=100000 --set box.N=2000 --set output.snapshots_every_cpp=5",
                     true, "bash -c '\"$0\" \"$@\" & p=$!; sleep 3; kill -INT $p; sleep 0.05; kill -INT $p; wait $p' ");
  EXPECT_EQ(r.status, 130) << r.out;
  EXPECT_NE(r.out.find("interrupted by SIGINT at "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(output written up to there)"), std::string::npos) << r.out;
  const auto s = run("spectrum " + h5 + " --json");
  EXPECT_EQ(s.status, 0) << s.out;
  std::remove(h5.c_str());
}

// --out takes any file name: a quote, a backslash and a newline in it are written as given (the
// name was wrapped in TOML quotes unescaped, so --out 'a"b.h5' wrote a file named "a"b.h5" with the
// quotes), and the resolved scene stored in the file stays valid TOML (the detector's verdict of
// `granmix spectrum` reads it back: its keys are present only when it parsed).
TEST(CliRun, OutputNamesAreTakenAsGiven) {
  for (const std::string name : {"tests_cli_we\"ird.h5", "tests_cli_back\\slash.h5", "tests_cli_new\nline.h5"}) {
    const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/" + name;
    std::remove(h5.c_str());
    std::string quoted = "'";  // a shell word for the name (no single quote in these names)
    quoted += h5 + "'";
    const auto r = run("run " + write_scene("names", kRunScene) + " --quiet --set run.cpp=12 --out " + quoted);
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_TRUE(std::filesystem::exists(h5)) << "no file named " << h5;
    const auto s = run("spectrum " + quoted + " --json");
    EXPECT_EQ(s.status, 0) << s.out;
    EXPECT_TRUE(has_key(s.out, "vortex_unstable")) << name << "\n" << s.out;
    std::remove(h5.c_str());
  }
}

// granmix/replicates holds one row per replicate: its seed (run.seed + k), verdict, onset and
// figures, consistent with the run's JSON (the count of unstable replicates; the mean T1/T2 and
// cooling rate, to 1e-12 relative: the same numbers summed in another order). Box 1.04 L_vortex
// (N = 500 of the default mixture) and 100 cpp, so the detector judges every replicate.
TEST(CliRun, ReplicateTableHoldsEachReplicate) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_replicates.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("reps", kRunScene) + " --json --replicates 4 --set box.N=500 --set run.cpp=100 --out " + h5);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto seed = granmix::io::h5_read_doubles(h5, "/granmix/replicates/seed");
  ASSERT_EQ(seed.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(seed[k], 3.0 + k);  // kRunScene's seed is 3
  const auto unstable = granmix::io::h5_read_doubles(h5, "/granmix/replicates/vortex_unstable");
  const auto onset = granmix::io::h5_read_doubles(h5, "/granmix/replicates/vortex_onset_cpp");
  ASSERT_EQ(unstable.size(), 4u);
  ASSERT_EQ(onset.size(), 4u);
  double n_unstable = 0;
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(unstable[k] == 0.0 || unstable[k] == 1.0) << k << ": " << unstable[k];  // judged
    n_unstable += unstable[k];
    EXPECT_EQ(std::isnan(onset[k]), unstable[k] == 0.0) << k;  // an onset exactly for the unstable
  }
  EXPECT_EQ(n_unstable, number_of(r.out, "unstable_replicates")) << r.out;
  for (const char* key : {"cooling_rate_per_cpp", "collision_rate_over_enskog", "p_over_nT"}) {
    const auto v = granmix::io::h5_read_doubles(h5, std::string("/granmix/replicates/") + key);
    ASSERT_EQ(v.size(), 4u) << key;
    const double mean = (v[0] + v[1] + v[2] + v[3]) / 4.0;
    EXPECT_NEAR(mean, number_of(r.out, key), 1e-12 * std::abs(mean)) << key;
  }
  // T1/T2: each row the ratio of its mean T1/T and T2/T, the ensemble's the ratio of their sums
  const auto a = granmix::io::h5_read_doubles(h5, "/granmix/replicates/T1_over_T");
  const auto b = granmix::io::h5_read_doubles(h5, "/granmix/replicates/T2_over_T");
  const auto q = granmix::io::h5_read_doubles(h5, "/granmix/replicates/T1_over_T2");
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(q[k], a[k] / b[k], 1e-14 * q[k]) << k;
  const double ens = (a[0] + a[1] + a[2] + a[3]) / (b[0] + b[1] + b[2] + b[3]);
  EXPECT_NEAR(ens, number_of(r.out, "T1_over_T2"), 1e-12 * ens);
  for (const auto& x : granmix::io::h5_read_doubles(h5, "/granmix/replicates/stopped")) EXPECT_EQ(x, 0.0);
  std::remove(h5.c_str());
}

// An ensemble's verdict names a replicate that has it: vortex_reason is the first unstable
// replicate's (before 2026-12-22 it was replicate 0's, "stable: ..." beside vortex_unstable = true,
// a helper's probe), vortex_reason_replicate says which, and every unstable replicate has an onset
// (one whose last record dipped below dominance by 3 had NaN). The default scene at 1.1 L_vortex,
// 400 cpp, seeds 15 and 16 (replicates 14 and 15 of the README's bracket with seed 1, where 1 of 24
// is unstable): seed 15 stable, 16 unstable. Event
// engine: the same trajectory every run; an engine or detector change that moves these seeds'
// verdicts fails the first checks, and then two neighbouring seeds of different verdicts serve
// (`granmix run S --set run.seed=1 --replicates 24 --out F.h5`, granmix/replicates/vortex_unstable).
TEST(CliRun, EnsembleVerdictNamesAnUnstableReplicate) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_witness.h5";
  std::remove(h5.c_str());
  // kScene is the default scene's mixture
  const auto r = run("run " + write_scene("witness", kScene) + " --set box.L_over_L_vortex=1.1 --set run.cpp=400" +
                     " --set run.seed=15 --json --quiet --replicates 2 --threads 1 --out " + h5);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto unstable = granmix::io::h5_read_doubles(h5, "/granmix/replicates/vortex_unstable");
  const auto onset = granmix::io::h5_read_doubles(h5, "/granmix/replicates/vortex_onset_cpp");
  ASSERT_EQ(unstable.size(), 2u);
  ASSERT_EQ(unstable[0], 0.0) << "seed 15 is no longer stable here: pick two other seeds (see above)";
  ASSERT_EQ(unstable[1], 1.0) << "seed 16 is no longer unstable here: pick two other seeds (see above)";
  EXPECT_NE(r.out.find("\"vortex_unstable\": true"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"vortex_reason\": \"unstable: "), std::string::npos) << r.out;
  EXPECT_EQ(number_of(r.out, "vortex_reason_replicate"), 1.0) << r.out;
  EXPECT_TRUE(std::isfinite(onset[1])) << "an unstable replicate without an onset";
  EXPECT_EQ(number_of(r.out, "vortex_onset_cpp"), onset[1]) << r.out;
  std::remove(h5.c_str());
}

// The verdict of R > 1 replicates none of which the detector judged (each too short for its
// windows: 50 cpp against skip_cpp + window_cpp = 70) is null, as it is for one replicate; before
// 2026-12-22 it read false ("0 of 2 unstable"). granmix/summary holds the JSON's figures (NaN for
// its nulls), not only a few of them.
TEST(CliRun, UnjudgedReplicatesHaveNoVerdictAndTheSummaryHoldsTheFigures) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_unjudged.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("unjudged", kRunScene) + " --json --replicates 2 --set run.cpp=50 --out " + h5);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("\"vortex_unstable\": null"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"vortex_onset_cpp\": null"), std::string::npos) << r.out;
  EXPECT_EQ(number_of(r.out, "judged_replicates"), 0.0) << r.out;
  EXPECT_TRUE(std::isnan(granmix::io::h5_read_attribute(h5, "/granmix/summary", "vortex_unstable")));
  for (const char* key : {"cpp", "tau", "collisions", "T1_over_T2", "T1_over_T2_err", "cooling_rate_per_cpp_err",
                          "collision_rate_over_enskog", "events_per_collision", "theory_L_vortex_over_sigma12"})
    EXPECT_EQ(granmix::io::h5_read_attribute(h5, "/granmix/summary", key), number_of(r.out, key)) << key;
  std::remove(h5.c_str());
}

// Every `time` dataset of one file is the same clock, the time of the dynamics without rescaling
// (README, Outputs): the samples', the mode records' and the snapshots' agree where their cpp
// agree. Before 2026-12-22 the mode records and snapshots held the engine's rescaled clock, which
// parts from it at the first rescale (here ~25 cpp: at 50 cpp 24.22 against 60.74). Both engines.
TEST(CliRun, AllTimeDatasetsAreTheUnscaledClock) {
  for (const char* engine : {"event", "soft"}) {
    const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_clock_" + engine + ".h5";
    std::remove(h5.c_str());
    const auto r = run("run " + write_scene("clock", kRunScene) + " --quiet --engine " + engine +
                       " --set run.cpp=50 --set box.N=300 --set output.snapshots_every_cpp=10 --out " + h5);
    ASSERT_EQ(r.status, 0) << r.out;
    const auto cpp = granmix::io::h5_read_doubles(h5, "/observables/cpp/value");
    const auto t = granmix::io::h5_read_doubles(h5, "/observables/cpp/time");
    const auto lnT = granmix::io::h5_read_doubles(h5, "/observables/ln_temperature_unscaled/value");
    ASSERT_EQ(cpp.size(), t.size());
    ASSERT_LT(lnT.back(), std::log(1.0 / 16.0)) << engine << ": the run must have rescaled";
    auto time_at = [&](double c) {  // the samples' time at cpp c (samples every 1 cpp: c is one of them)
      for (std::size_t k = 0; k < cpp.size(); ++k)
        if (std::abs(cpp[k] - c) < 1e-9) return t[k];
      return std::numeric_limits<double>::quiet_NaN();
    };
    int compared = 0;
    for (const char* group : {"/observables/modes/cpp", "/particles/all/position"}) {
      const auto c = granmix::io::h5_read_doubles(h5, std::string(group) + (group[1] == 'o' ? "/value" : "/cpp"));
      const auto tt = granmix::io::h5_read_doubles(h5, std::string(group) + "/time");
      ASSERT_EQ(c.size(), tt.size()) << group;
      for (std::size_t k = 0; k < c.size(); ++k) {
        const double ts = time_at(c[k]);
        if (std::isnan(ts)) continue;
        // the same clock read at the same state: equal but for the last bits of its sum
        EXPECT_NEAR(tt[k], ts, 1e-12 * std::max(1.0, ts)) << engine << " " << group << " at " << c[k] << " cpp";
        ++compared;
      }
    }
    EXPECT_GE(compared, 10) << engine;  // snapshots at 0, 10, ..., 50 and the mode records
    // H5MD steps, one clock for every element: the collisions since cooling started, cpp N / 2
    // (before 2026-12-22 each element's record index: position step 3 was cpp 30, the samples'
    // step 3 cpp 3). The time-independent shells and vectors are plain datasets, not series.
    const double N = granmix::io::h5_read_doubles(h5, "/particles/all/mass").size();
    int steps = 0;
    for (const char* group : {"/observables/cpp", "/observables/virial", "/observables/modes/cpp", "/particles/all/position"}) {
      const auto c = group[1] == 'o' ? cpp : granmix::io::h5_read_doubles(h5, std::string(group) + "/cpp");
      const auto cc = std::string(group) == "/observables/modes/cpp" ? granmix::io::h5_read_doubles(h5, std::string(group) + "/value") : c;
      const auto step = granmix::io::h5_read_doubles(h5, std::string(group) + "/step");
      ASSERT_EQ(step.size(), cc.size()) << engine << " " << group;
      for (std::size_t k = 0; k < step.size(); ++k, ++steps)
        EXPECT_EQ(step[k], std::llround(cc[k] * N / 2.0)) << engine << " " << group << " record " << k;
    }
    EXPECT_GT(steps, 100) << engine;
    std::vector<std::size_t> shape;
    EXPECT_EQ(granmix::io::h5_read_doubles(h5, "/observables/modes/shells", &shape).size(), 4u) << engine;
    std::remove(h5.c_str());
  }
}

// Records are made only of new states and at the cpp asked for. A soft step at the stiffest
// settings allowed (overlap 0.1, 10 steps per contact: ~0.04 cpp per step at N = 228) and an
// event collision (2/N cpp) can pass a schedule's next point: before 2026-12-22 the soft engine
// took 200 steps (~8 cpp) before its first look in each advance, so every record overshot by
// that, and records of the same state were repeated, which the detector refused ("records must
// be in increasing cpp") and the event engine wrote as duplicate samples (sample_every_cpp below
// 2/N).
TEST(CliRun, RecordsAreNewStatesAtTheirCpp) {
  struct Case {
    std::string args;
    double every, overshoot;
  } cases[] = {
      // soft: a look every few steps near the target, each step ~0.04 cpp (measured gaps <= 1.27 cpp)
      {"--engine soft --kokkos-threads=1 --set engine.overlap=0.1 --set engine.steps_per_contact=10 --set run.cpp=80", 1.0, 0.5},
      // event: one collision, 2/N = 0.0088 cpp at N = 228
      {"--set run.sample_every_cpp=0.004 --set analysis.modes_every_cpp=0.004 --set run.cpp=80", 0.004, 2.0 / 228 + 1e-9},
  };
  for (const auto& c : cases) {
    const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_records.h5";
    std::remove(h5.c_str());
    const auto r = run("run " + write_scene("records", kRunScene) + " --json " + c.args + " --out " + h5);
    ASSERT_EQ(r.status, 0) << c.args << "\n" << r.out;
    EXPECT_TRUE(has_key(r.out, "vortex_unstable")) << r.out;
    for (const char* d : {"/observables/cpp/value", "/observables/modes/cpp/value"}) {
      const auto cpp = granmix::io::h5_read_doubles(h5, d);
      ASSERT_GT(cpp.size(), 10u) << d;
      double gap = 0;
      for (std::size_t k = 1; k < cpp.size(); ++k) {
        EXPECT_GT(cpp[k], cpp[k - 1]) << c.args << " " << d << " record " << k;
        gap = std::max(gap, cpp[k] - cpp[k - 1]);
      }
      EXPECT_LE(gap, c.every + c.overshoot) << c.args << " " << d;
    }
    std::remove(h5.c_str());
  }
}

// A run that stalls (inelastic collapse without the TC model) counted collisions at a clock that
// stood still until the stall guard fired: its last samples (5 to 25 cpp at alpha = 0.1, N = 500)
// had ever more cpp and one time, and the cooling fit over them read 1.7e-16 per cpp (theory
// 0.33), printed as a figure. The records now end where the clock last moved.
TEST(CliRun, StalledRunRecordsEndWhereTheClockStopped) {
  const std::string scene = write_scene("collapse", R"(
[mixture]
masses = [1.0]
diameters = [1.0]
fractions = [1.0]
alpha = 0.1
phi = 0.1
[box]
N = 500
[engine]
tc = 0
[run]
cpp = 500
skip_cpp = 2
)");
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_collapse.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + scene + " --json --out " + h5);
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("inelastic collapse"), std::string::npos) << r.out;
  const auto t = granmix::io::h5_read_doubles(h5, "/observables/cpp/time");
  ASSERT_GE(t.size(), 3u);
  for (std::size_t k = 1; k < t.size(); ++k) EXPECT_GT(t[k], t[k - 1]) << "sample " << k;
  // whatever figure is printed is the dynamics before the stall, not a rate of ~0
  const double c = number_of(r.out, "cooling_rate_per_cpp");
  if (!std::isnan(c)) {
    EXPECT_GT(c, 0.05) << r.out;
  }
  std::remove(h5.c_str());
}

TEST(CliRun, VortexOffRemovesTheDetector) {
  const auto r = run("run " + write_scene("run3", kRunScene) + " --json --set analysis.vortex=false");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(has_key(r.out, "vortex_unstable"));
}

TEST(CliRun, HdfOutputReadsBackAndSpectrumJudgesIt) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_run.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("run4", kRunScene) + " --out " + h5 + " --quiet --set analysis.window_cpp=20");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto s = run("spectrum " + h5 + " --json --grid 16");
  ASSERT_EQ(s.status, 0) << s.out;
  for (const char* k : {"E_perp", "E_density", "grid_k", "grid_E_perp", "grid_E_par", "grid_E_density", "vortex_unstable", "vortex_onset_cpp"})
    EXPECT_TRUE(has_key(s.out, k)) << k << "\n" << s.out;
  EXPECT_NE(s.out.find("\"vortex_unstable\": false"), std::string::npos) << s.out;  // 0.8 L_vortex: stable
  // The stored scene re-runs: `scene check` accepts the TOML written into the file.
  const auto t = run("spectrum " + h5);
  EXPECT_EQ(t.status, 0);
  EXPECT_NE(t.out.find("vortex detector: stable"), std::string::npos) << t.out;
}

namespace {
/// Copy of `src` at `dst` with `dataset` replaced by doubles of the given shape (HDF5 C API).
/// With values empty and `chunk` given, the dataset is chunked and never written: a file of a few
/// KB that declares a dataset of any size.
void write_variant(const std::string& src, const std::string& dst, const std::string& dataset,
                   const std::vector<double>& values, const std::vector<hsize_t>& shape,
                   const std::vector<hsize_t>& chunk = {}) {
  std::filesystem::copy_file(src, dst, std::filesystem::copy_options::overwrite_existing);
  const hid_t f = H5Fopen(dst.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Ldelete(f, dataset.c_str(), H5P_DEFAULT), 0) << dataset;
  const hid_t sp = H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (!chunk.empty()) H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  const hid_t d = H5Dcreate2(f, dataset.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  ASSERT_GE(d, 0);
  if (!values.empty()) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(d);
  H5Sclose(sp);
  H5Fclose(f);
}
/// The shape of a dataset of an HDF5 file.
std::vector<hsize_t> dataset_shape(const std::string& path, const std::string& dataset) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)));
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return dims;
}
}  // namespace

// `granmix spectrum` checks every array of the file against the others before it reads them: a
// file from another H5MD writer or edited by hand is refused with the dataset named (status 2),
// never read out of bounds. Before, species -1, an empty snapshot list or a missing cpp crashed
// it (SIGSEGV), a short velocity or mass array was read past its end and printed figures, and
// species 1e9 sized a mass table of 8 GB.
TEST(CliSpectrum, MalformedFilesAreRefusedNamingTheDataset) {
  const std::string dir = std::string(GRANMIX_BINARY_DIR) + "/";
  const std::string h5 = dir + "tests_cli_spec_base.h5";
  std::remove(h5.c_str());
  const auto r = run("run " + write_scene("spec_base", kRunScene) + " --out " + h5 + " --quiet --set run.cpp=20");
  ASSERT_EQ(r.status, 0) << r.out;
  ASSERT_EQ(run("spectrum " + h5 + " --json").status, 0);  // the unmodified file is read
  const auto shape = dataset_shape(h5, "/particles/all/position/value");
  ASSERT_EQ(shape.size(), 3u);
  const hsize_t S = shape[0], N = shape[1];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> pos_nan(S * N * 3, nan);
  std::vector<double> species_neg(N, -1.0), species_big(N, 1e9), species_frac(N, 0.5);
  std::vector<double> mass_nan = granmix::io::h5_read_doubles(h5, "/particles/all/mass");
  mass_nan[1] = nan;
  std::vector<hsize_t> mshape;
  for (auto d : dataset_shape(h5, "/observables/modes/E_perp/value")) mshape.push_back(d);
  ASSERT_EQ(mshape.size(), 2u);
  // mode series the detector cannot judge: NaN, inf or negative spectra, a cpp axis that goes back
  // (before 2026-12-22: "stable" verdicts with reasons such as "growth -nan", or no verdict and no
  // message)
  auto modes_with = [&](double v) {
    auto e = granmix::io::h5_read_doubles(h5, "/observables/modes/E_perp/value");
    e[e.size() - 1] = v;
    return e;
  };
  auto cpp_back = granmix::io::h5_read_doubles(h5, "/observables/modes/cpp/value");
  ASSERT_GE(cpp_back.size(), 2u);
  cpp_back[1] = cpp_back[0];
  struct Case {
    std::string name, dataset;
    std::vector<double> values;
    std::vector<hsize_t> shape;
    std::string expect;
    std::vector<hsize_t> chunk = {};
  } cases[] = {
      {"s0", "/particles/all/position/value", {}, {0, N, 3}, "holds no snapshot"},
      {"sneg", "/particles/all/species", species_neg, {N}, "/particles/all/species[0] = -1, need an integer in [0, 255]"},
      {"sbig", "/particles/all/species", species_big, {N}, "/particles/all/species[0] = 1e+09"},
      {"sfrac", "/particles/all/species", species_frac, {N}, "/particles/all/species[0] = 0.5"},
      {"mshort", "/particles/all/mass", {1.0, 1.0, 1.0}, {3}, "must hold N = " + std::to_string(N) + " values (they hold 3 and"},
      {"vshort", "/particles/all/velocity/value", std::vector<double>(9, 1.0), {1, 3, 3}, "must have the shape of the positions"},
      {"edges", "/particles/all/box/edges", {1.0, 2.0, 3.0}, {3}, "the box must be a cube"},
      {"edges0", "/particles/all/box/edges", {}, {0}, "must hold the box side"},
      {"cpp0", "/particles/all/position/cpp", {}, {0}, "/particles/all/position/cpp must hold one value per snapshot"},
      {"posnan", "/particles/all/position/value", pos_nan, {S, N, 3}, "particle 0 has a position or velocity that is not finite"},
      {"mzero", "/particles/all/mass", std::vector<double>(N, 0.0), {N}, "mass[0] = 0"},
      {"shells", "/observables/modes/shells", {nan, 2.0}, {2}, "/observables/modes/shells must hold integers"},
      // declared [1e6][1e6][3] in a few KB: "internal error: std::bad_alloc" before
      {"huge", "/particles/all/position/value", {}, {1000000, 1000000, 3}, "holds 3e+12 values", {1, 1000, 3}},
      {"modes", "/observables/modes/E_perp/value", std::vector<double>(6, 1.0), {3, 2}, "/observables/modes: the E_perp, E_par and E_density series must be"},
      {"mnan", "/particles/all/mass", mass_nan, {N}, "/particles/all/mass[1] = nan, need a finite mass > 0"},
      {"Enan", "/observables/modes/E_perp/value", modes_with(nan), mshape, "= nan: a spectrum must be finite and >= 0"},
      {"Eneg", "/observables/modes/E_perp/value", modes_with(-1.0), mshape, "= -1: a spectrum must be finite and >= 0"},
      {"Einf", "/observables/modes/E_perp/value", modes_with(std::numeric_limits<double>::infinity()), mshape, "= inf: a spectrum"},
      {"mcpp", "/observables/modes/cpp/value", cpp_back, {cpp_back.size()}, "/observables/modes/cpp/value must be finite and increasing (record 1"},
  };
  for (const auto& c : cases) {
    const std::string f = dir + "tests_cli_spec_" + c.name + ".h5";
    write_variant(h5, f, c.dataset, c.values, c.shape, c.chunk);
    const auto s = run("spectrum " + f);
    EXPECT_EQ(s.status, 2) << c.name << "\n" << s.out;
    EXPECT_NE(s.out.find(c.expect), std::string::npos) << c.name << "\n" << s.out;
  }
}

// A --grid whose transforms exceed 90 % of the memory available is refused with the largest grid
// that fits (M = 1024 with two species needs 56 GiB: on a 24 GiB machine it was the kernel's
// out-of-memory kill). Skipped on a machine that could hold it.
TEST(CliSpectrum, GridTooLargeForTheMachineIsRefused) {
  std::ifstream mi("/proc/meminfo");
  std::string line;
  double avail = 0;
  while (std::getline(mi, line))
    if (line.rfind("MemAvailable:", 0) == 0) avail = std::atof(line.c_str() + 13) * 1024.0;
  const double m = 1024, need = 8 * m * m * m + 6 * 16 * m * m * (m / 2 + 1);  // GridSpectrum::bytes(1024, 2)
  if (!(avail > 0) || need <= 0.9 * avail) GTEST_SKIP() << "this machine could hold --grid 1024";
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_spec_grid.h5";
  std::remove(h5.c_str());
  ASSERT_EQ(run("run " + write_scene("spec_grid", kRunScene) + " --out " + h5 + " --quiet --set run.cpp=5").status, 0);
  const auto s = run("spectrum " + h5 + " --grid 1024");
  EXPECT_EQ(s.status, 2) << s.out;
  EXPECT_NE(s.out.find("--grid 1024 needs about 56.1 GiB for 2 species"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("use --grid "), std::string::npos) << s.out;
}

// Flags given with values the scene would refuse are refused, not read as "not given"; --grid
// is checked at parsing and names itself.
TEST(CliRun, OutOfRangeFlagsAreErrors) {
  const std::string f = write_scene("flags", kRunScene);
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"run " + f + " --replicates 0", "run.replicates = 0 is outside the allowed range [1, 100000]"},
      {"run " + f + " --replicates -3", "run.replicates = -3 is outside the allowed range"},
      {"run " + f + " --threads -1", "run.threads = -1 is outside the allowed range [0, 4096]"},
      // beyond int: CLI11's typed option said only "Could not convert: --replicates = ..."
      {"run " + f + " --replicates 100000000000", "run.replicates = 100000000000 is outside the allowed range [1, 100000]"},
      {"run " + f + " --threads 99999999999", "run.threads = 99999999999 is outside the allowed range [0, 4096]"},
      {"run " + f + " --replicates 99999999999999999999", "--replicates 99999999999999999999 is not representable in 64 bits"},
      {"run " + f + " --replicates 1e3", "--replicates must be an integer, got '1e3'"},
      {"modes " + f + " --threads two", "--threads must be an integer, got 'two'"},
      {"modes " + f + " --replicates 0", "run.replicates = 0 is outside the allowed range"},
      {"spectrum /nonexistent.h5 --grid -5", "--grid: -5 is outside the allowed range: an even M in [4, 1024]"},
      {"spectrum /nonexistent.h5 --grid 3", "--grid: 3 is outside the allowed range"},
      // an empty --engine was taken as not given (the scene's engine ran)
      {"run " + f + " --engine ''", "engine.kind = \"\" is not allowed; allowed values: \"event\", \"soft\""},
      // Kokkos ignores flags it does not know: --kokkos-thread=1 ran on every thread
      {"run " + f + " --engine soft --kokkos-thread=1", "unknown Kokkos flag --kokkos-thread=1 (did you mean --kokkos-threads?)"},
      {"run " + f + " --engine soft --kokkos-foo=1", "unknown Kokkos flag --kokkos-foo=1"},
      {"run " + f + " --engine soft --kokkos-threads 2", "--kokkos-threads needs its value after '=' (e.g. --kokkos-threads=2)"},
  };
  for (const auto& c : cases) {
    const auto r = run(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.args << "\n" << r.out;
  }
}

TEST(CliRun, UnwritableOutputIsAnInputError) {
  const auto r = run("run " + write_scene("run5", kRunScene) + " --out /nonexistent-dir/x.h5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("output.file"), std::string::npos) << r.out;
}

// An existing file is replaced only when it is an earlier HDF5 output: `--out SCENE.toml`
// replaced the scene with the run's output (status 0) before 2026-12-22. Also for modes; an
// earlier output and an empty file are still overwritten.
TEST(CliRun, OutputDoesNotReplaceAFileThatIsNotHdf5) {
  const std::string scene = write_scene("keep_me", kRunScene);
  for (const char* cmd : {"run", "modes"}) {
    const auto r = run(std::string(cmd) + " " + scene + " --set run.cpp=5 --out " + scene);
    EXPECT_EQ(r.status, 2) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("exists and is not an HDF5 file"), std::string::npos) << r.out;
  }
  EXPECT_EQ(run("scene check " + scene).status, 0);  // still the scene
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_rewrite.h5";
  std::ofstream(h5).close();  // empty
  EXPECT_EQ(run("run " + scene + " --quiet --set run.cpp=5 --out " + h5).status, 0);
  EXPECT_EQ(run("run " + scene + " --quiet --set run.cpp=5 --out " + h5).status, 0);  // over the earlier output
  std::remove(h5.c_str());
}

TEST(CliRun, SoftEngineJson) {
  const auto r = run("run " + write_scene("run6", kRunScene) +
                     " --engine soft --set run.cpp=5 --set run.skip_cpp=1 --json --kokkos-threads=1");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* k : {"particle_steps_per_second", "steps", "max_overlap_over_sigma", "threads", "kokkos_backend",
                        "cooling_rate_per_cpp"})
    EXPECT_TRUE(has_key(r.out, k)) << k << "\n" << r.out;
}

// Kokkos' OpenMP backend holds at most 512 threads and wrote past its table for more: 700
// threads, by flag or by OMP_NUM_THREADS, ended in SIGSEGV inside Kokkos::initialize. Such a
// count, a malformed one ("abc" threw std::invalid_argument "stoi", reported as an internal error),
// and any flag Kokkos itself refuses are input errors (status 2) naming the flag or variable.
TEST(CliRun, KokkosThreadCountsOutsideWhatKokkosHoldsAreRefused) {
  const std::string f = write_scene("kokkos_flags", kRunScene) + " --engine soft --quiet --set run.cpp=1";
  struct Case {
    std::string prefix, args, expect;
  } cases[] = {
      {"", "--kokkos-threads=700", "--kokkos-threads = 700 is outside the allowed range: an integer in [1, 512]"},
      {"", "--kokkos-threads=abc", "--kokkos-threads = abc is outside the allowed range"},
      {"", "--kokkos-num-threads=0", "--kokkos-num-threads = 0 is outside the allowed range"},
      {"env OMP_NUM_THREADS=700 ", "", "OMP_NUM_THREADS = 700 is outside the allowed range"},
      {"env KOKKOS_NUM_THREADS=9999 ", "", "KOKKOS_NUM_THREADS = 9999 is outside the allowed range"},
  };
  for (const auto& c : cases) {
    const auto r = run("run " + f + " " + c.args, true, c.prefix);
    EXPECT_EQ(r.status, 2) << c.prefix << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.prefix << c.args << "\n" << r.out;
  }
  // Kokkos 3.4 throws on a malformed --kokkos-numa (reported as an input error); a Kokkos 4.x
  // of the user's may warn and go on: either is accepted, a crash is not
  const auto numa = run("run " + f + " --kokkos-numa=abc");
  EXPECT_TRUE(numa.status == 0 ||
              (numa.status == 2 && numa.out.find("Kokkos refused its command-line flags (--kokkos-numa=abc)") != std::string::npos))
      << numa.status << "\n" << numa.out;
  const auto ok = run("run " + f + " --json --kokkos-threads=2", false);
  EXPECT_EQ(ok.status, 0) << ok.out;
}

TEST(CliRun, SoftEngineStdoutIsOnlyJson) {
  // stdout of --json must be one JSON object and nothing else (Kokkos' OpenMP start-up advice on
  // stdout once broke this when OMP_PROC_BIND was unset): the test unsets it for the child.
  unsetenv("OMP_PROC_BIND");
  unsetenv("OMP_PLACES");
  const auto r = run("run " + write_scene("run7", kRunScene) +
                         " --engine soft --set run.cpp=3 --set run.skip_cpp=1 --json --kokkos-threads=1",
                     /*with_stderr=*/false);
  ASSERT_EQ(r.status, 0) << r.out;
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.front(), '{') << r.out;
  EXPECT_EQ(r.out[r.out.find_last_not_of(" \n")], '}') << r.out;
  // More threads than cores: Kokkos 3.4 printf's "WARNING: You are likely oversubscribing your
  // CPU cores" to stdout, before the object (a helper's probe, 2026-12-22); it goes to stderr now.
  // 64 threads exceed this machine's cores (a machine with more runs the check without the warning).
  const auto o = run("run " + write_scene("run7", kRunScene) +
                         " --engine soft --set run.cpp=3 --set run.skip_cpp=1 --json --kokkos-threads=64",
                     /*with_stderr=*/false);
  ASSERT_EQ(o.status, 0) << o.out;
  ASSERT_FALSE(o.out.empty());
  EXPECT_EQ(o.out.front(), '{') << o.out;
  EXPECT_EQ(o.out.find("WARNING"), std::string::npos) << o.out;
  const auto e = run("run " + write_scene("run7", kRunScene) +
                     " --engine soft --set run.cpp=3 --set run.skip_cpp=1 --json --kokkos-threads=64");  // both streams
  if (std::thread::hardware_concurrency() < 64) {
    EXPECT_NE(e.out.find("oversubscribing"), std::string::npos) << e.out;  // the warning is kept: on stderr
  }
}

TEST(CliModes, RefusesAnUnstableBox) {
  const auto r = run("modes " + write_scene("modes1", kRunScene) + " --set box.L_over_L_vortex=1.2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("needs a stable box"), std::string::npos) << r.out;
}

// A detector with no shell above analysis.low_n2 (analysis.shells = 1; low_n2 = 4 with 4 shells)
// is refused by `scene check` and before a run, naming both keys; before 2026-12-22 scene check
// passed it and the run stopped after the whole simulation ("the series needs shells on both
// sides of low_n2"), `modes` too, even with the detector off (it switched it on: its file's scene
// then read vortex = true). `modes` records the modes without the detector where the scene has
// it off, so one shell fits (the fixed-zeta0 fit needs only one). 60 cpp are too few records for
// a rate: the shell still has its row, unmeasured (before, the rows were missing).
TEST(CliModes, OneShellWithoutTheDetector) {
  const std::string scene = write_scene("modes_one", kRunScene);
  for (const char* set : {" --set analysis.shells=1", " --set analysis.low_n2=4"}) {
    const auto c = run("scene check " + scene + set);
    EXPECT_EQ(c.status, 2) << set << "\n" << c.out;
    EXPECT_NE(c.out.find("none above analysis.low_n2"), std::string::npos) << c.out;
    EXPECT_NE(run("run " + scene + set + " --quiet").out.find("raise analysis.shells to at least"), std::string::npos);
  }
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_modes_one.h5";
  std::remove(h5.c_str());
  const auto m = run("modes " + scene + " --set analysis.shells=1 --set analysis.vortex=false --set run.cpp=60 --quiet --json --out " + h5);
  ASSERT_EQ(m.status, 0) << m.out;
  EXPECT_NE(m.out.find("\"shell_n2\": [1]"), std::string::npos) << m.out;
  const std::string stored = granmix::io::h5_read_string(h5, "/granmix/scene");
  EXPECT_NE(stored.find("vortex = false"), std::string::npos) << stored;
  std::remove(h5.c_str());
}

// A signal before any replicate has finished: `modes --json` prints its one object with the
// error, and `--out` writes the file (before 2026-12-22: no JSON, no file; a helper's probe).
TEST(CliModes, InterruptBeforeAnyReplicateFinishedStillReports) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_modes_int0.h5";
  std::remove(h5.c_str());
  const auto r = run("modes " + write_scene("modes_int0", kRunScene) + " --set run.cpp=1e5 --json --out " + h5, false,
                     "timeout --preserve-status -s INT 1 ");
  EXPECT_EQ(r.status, 130) << r.out;
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.front(), '{') << r.out;
  EXPECT_NE(r.out.find("\"replicates\": 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no replicate had finished"), std::string::npos) << r.out;
  EXPECT_NE(granmix::io::h5_read_string(h5, "/granmix/scene").find("[mixture]"), std::string::npos);
  std::remove(h5.c_str());
}

TEST(CliModes, PrintsMeasuredBesideTheory) {
  const auto r = run("modes " + write_scene("modes2", kRunScene) + " --json --set run.cpp=60 --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* k : {"zeta0_star", "zeta0_star_err", "eta_star", "eta_star_err", "kc_perp", "kc_perp_err",
                        "L_vortex_over_sigma12", "L_vortex_over_sigma12_err", "theory_eta_star", "zeta0_star_direct",
                        "zeta0_star_direct_err", "fixed_zeta0_valid", "eta_star_fixed_zeta0", "eta_star_fixed_zeta0_err",
                        "L_vortex_over_sigma12_fixed_zeta0", "L_vortex_over_sigma12_fixed_zeta0_err"})
    EXPECT_TRUE(has_key(r.out, k)) << k << "\n" << r.out;
  // The direct cooling rate in the fit's units, -(1/2) d ln T / d tau: within 20 % of Enskog's zeta0* (finite-size
  // deviations at 0.8 L_vortex are 6-9 %, README; one 60-cpp run adds a few %). Loose, but it catches a per-cpp
  // rate (0.3x here) or a missing factor 1/2.
  const double zd = number_of(r.out, "zeta0_star_direct"), zt = number_of(r.out, "theory_zeta0_star");
  EXPECT_NEAR(zd, zt, 0.2 * zt) << r.out;
}

// A free fit that is not valid (scenes/monodisperse.toml's system, 4 runs of 60 cpp: fewer than
// two shells usable) and shells whose rate was not measured print "n/a" and JSON null, not the
// fit's zeros (before 2026-12-22: "zeta0* 0 +- 0"); the fit with the direct cooling rate stays.
// `modes --out` (and output.file) writes the run's layout for the replicates fitted, the fit's
// figures as granmix/summary attributes, the per-shell rates and autocorrelations under
// granmix/relaxation and the amplitudes they come from (observables/modes/w_perp). Before
// 2026-12-22 the option was listed and no file was written.
TEST(CliModes, OutputHoldsTheFitAndItsData) {
  const std::string h5 = std::string(GRANMIX_BINARY_DIR) + "/tests_cli_modes.h5";
  std::remove(h5.c_str());
  const auto r = run("modes " + write_scene("modes_out", kRunScene) + " --json --quiet --set run.cpp=60 --replicates 2 --out " + h5);
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* key : {"zeta0_star_direct", "theory_eta_star", "cooling_rate_per_cpp"})
    EXPECT_EQ(granmix::io::h5_read_attribute(h5, "/granmix/summary", key), number_of(r.out, key)) << key;
  const auto n2 = granmix::io::h5_read_doubles(h5, "/granmix/relaxation/shell_n2");
  const auto rate = granmix::io::h5_read_doubles(h5, "/granmix/relaxation/s_perp");
  ASSERT_EQ(n2.size(), 4u);  // analysis.shells = 4
  ASSERT_EQ(rate.size(), 4u);
  EXPECT_EQ(n2[0], 1.0);
  const auto at = r.out.find("\"s_perp\": [");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_EQ(rate[0], std::strtod(r.out.c_str() + at + 11, nullptr)) << r.out;  // shell 1 is measured here
  std::vector<std::size_t> shape;
  const auto lag = granmix::io::h5_read_doubles(h5, "/granmix/relaxation/shell_1/lag_tau");
  const auto c = granmix::io::h5_read_doubles(h5, "/granmix/relaxation/shell_1/c");
  ASSERT_GT(lag.size(), 2u);
  EXPECT_EQ(c.size(), lag.size());
  EXPECT_NEAR(c[0], 1.0, 1e-12);  // normalised: c(0) = 1
  const auto vec = granmix::io::h5_read_doubles(h5, "/observables/modes/vectors", &shape);
  ASSERT_EQ(shape.size(), 2u);
  const std::size_t V = shape[0];
  EXPECT_EQ(shape[1], 3u);
  const auto w = granmix::io::h5_read_doubles(h5, "/observables/modes/w_perp/value", &shape);
  const auto mc = granmix::io::h5_read_doubles(h5, "/observables/modes/cpp/value");
  ASSERT_EQ(shape.size(), 2u);
  EXPECT_EQ(shape[0], mc.size());
  EXPECT_EQ(shape[1], 4 * V);  // 2 polarisations x (real, imaginary) per vector
  // replicate 1 has its own series
  EXPECT_EQ(granmix::io::h5_read_doubles(h5, "/observables/replicate_1/modes/cpp/value").size(), mc.size());
  std::remove(h5.c_str());
}

TEST(CliModes, UnmeasuredFiguresAreNull) {
  const char* scene = R"(
[mixture]
masses = [1.0]
diameters = [1.0]
fractions = [1.0]
alpha = 0.8
phi = 0.2
[box]
L_over_L_vortex = 0.6
[run]
cpp = 60
replicates = 4
)";
  const std::string f = write_scene("modes3", scene);
  const auto r = run("modes " + f + " --json --quiet");
  ASSERT_EQ(r.status, 0) << r.out;
  ASSERT_NE(r.out.find("\"valid\": false"), std::string::npos) << r.out;
  for (const char* k : {"zeta0_star", "eta_star", "kc_perp", "L_vortex_over_sigma12"})
    EXPECT_NE(r.out.find("\"" + std::string(k) + "\": null"), std::string::npos) << k << "\n" << r.out;
  EXPECT_NE(r.out.find("null]"), std::string::npos) << r.out;  // the highest shell's s_perp
  const auto t = run("modes " + f + " --quiet");
  ASSERT_EQ(t.status, 0) << t.out;
  EXPECT_NE(t.out.find("n/a"), std::string::npos) << t.out;
  EXPECT_EQ(t.out.find("0 +- 0 "), std::string::npos) << t.out;
}

// Ctrl-C during `granmix modes` (SIGINT after 3 s of a ~10^2 s run): the replicates that had
// finished are fitted and printed, the JSON counts them and names the stop, exit 130.
TEST(CliModes, InterruptFitsTheFinishedReplicates) {
  const auto r = run("modes " + write_scene("modes4", kRunScene) + " --json --quiet --set run.cpp=40" +
                         " --set run.replicates=20000",
                     false, "timeout --preserve-status -s INT 3 ");
  EXPECT_EQ(r.status, 130) << r.out;
  const double R = number_of(r.out, "replicates");
  EXPECT_GE(R, 1.0) << r.out;
  EXPECT_LT(R, 20000.0) << r.out;
  EXPECT_NE(r.out.find("\"error\": \"replicate seed "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("interrupted by SIGINT"), std::string::npos) << r.out;
}
