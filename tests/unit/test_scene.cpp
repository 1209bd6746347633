// Scene parsing: every validation error path names the key, the value and the allowed range;
// the resolved scene round-trips through TOML exactly.
#include <gtest/gtest.h>

#include <string>

#include "granmix/core/error.hpp"
#include "granmix/io/scene.hpp"

using granmix::core::InputError;
using granmix::io::parse_scene;

namespace {
const std::string kBase = R"(
[mixture]
x1 = 0.1
mass_ratio = 4.0
size_ratio = 1.0
phi = 0.2
alpha = 0.8
[box]
L_over_sigma12 = 8.0
[run]
cpp = 50
seed = 7
)";

std::string error_of(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse_scene(text, "test.toml", sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

::testing::AssertionResult mentions(const std::string& msg, const std::string& part) {
  if (msg.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "message \"" << msg << "\" lacks \"" << part << "\"";
}
}  // namespace

TEST(Scene, ParsesBinaryShorthand) {
  const auto sc = parse_scene(kBase, "test.toml");
  ASSERT_EQ(sc.mixture.species(), 2);
  EXPECT_DOUBLE_EQ(sc.mixture.mass[0], 4.0);
  EXPECT_DOUBLE_EQ(sc.mixture.fraction[0], 0.1);
  EXPECT_DOUBLE_EQ(sc.mixture.alpha_ij(0, 1), 0.8);
  EXPECT_DOUBLE_EQ(*sc.box.L_over_sigma12, 8.0);
  EXPECT_EQ(sc.run.seed, 7u);
  EXPECT_EQ(sc.engine.kind, "event");  // default
  EXPECT_TRUE(sc.run.rescale);         // default
}

TEST(Scene, PerPairAlphaOverridesCommon) {
  const auto sc = parse_scene(kBase, "t", {"mixture.alpha12=0.7"});
  EXPECT_DOUBLE_EQ(sc.mixture.alpha_ij(0, 0), 0.8);
  EXPECT_DOUBLE_EQ(sc.mixture.alpha_ij(0, 1), 0.7);
  EXPECT_DOUBLE_EQ(sc.mixture.alpha_ij(1, 0), 0.7);
}

// `scene keys` offers mixture.alpha as "float or matrix" for every form: the binary shorthand takes
// a 2 x 2 matrix too (before 2026-12-22: "mixture.alpha must be a number, got array"), equal to the
// same entries given as alpha11 / alpha22 / alpha12 (not both at once); a matrix that is not
// symmetric, has an entry out of range or the wrong shape is refused naming it.
TEST(Scene, BinaryShorthandTakesAnAlphaMatrix) {
  const auto m = parse_scene(kBase, "t", {"mixture.alpha=[[0.9, 0.8], [0.8, 0.7]]"}).mixture;
  const auto p = parse_scene(kBase, "t", {"mixture.alpha11=0.9", "mixture.alpha22=0.7", "mixture.alpha12=0.8"}).mixture;
  EXPECT_EQ(m.alpha, p.alpha);
  EXPECT_DOUBLE_EQ(m.alpha_ij(0, 0), 0.9);
  EXPECT_DOUBLE_EQ(m.alpha_ij(1, 1), 0.7);
  EXPECT_DOUBLE_EQ(m.alpha_ij(0, 1), 0.8);
  // a matrix and an alpha_ij beside it give that entry twice (helper probe: the general form took
  // alpha12 over the matrix silently)
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=[[0.9, 0.8], [0.8, 0.7]]", "mixture.alpha12=0.6"}),
                       "mixture.alpha12 and the matrix mixture.alpha both give that entry"));
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=[[0.9, 0.8], [0.7, 0.7]]"}), "must be symmetric (alpha12 = 0.8 but alpha21 = 0.7)"));
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=[[0.9, 0.8], [0.8, 1.7]]"}), "mixture.alpha22 = 1.7 is outside the allowed range (0, 1]"));
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=[[0.9, 0.8, 0.8], [0.8, 0.7]]"}), "mixture.alpha must be a number or a 2x2 matrix (row 1)"));
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=[0.9, 0.8]"}), "mixture.alpha must be a number or a 2x2 matrix (row 1)"));
}

// A --set value is one TOML value: a newline inside it made a second key, which was dropped
// silently (the first was applied).
TEST(SceneErrors, SetValueHoldsOneValue) {
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=0.7\nrun.cpp=5"}), "the value must be one TOML value"));
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha=0.7\nrun.cpp=5"}), "give each key its own --set"));
}

// The replicates' seeds run.seed + k stay in run.seed's range.
TEST(SceneErrors, LastReplicateSeedInRange) {
  EXPECT_TRUE(mentions(error_of(kBase, {"run.seed=9223372036854775806", "run.replicates=3"}),
                       "the last replicate's seed, run.seed + run.replicates - 1, must be at most 9223372036854775807"));
  EXPECT_EQ(error_of(kBase, {"run.seed=9223372036854775805", "run.replicates=3"}), "no error");
}

TEST(Scene, OverridesApply) {
  const auto sc = parse_scene(kBase, "t", {"engine.kind=soft", "run.cpp=12.5", "box.L_over_sigma12=9", "run.rescale=false"});
  EXPECT_EQ(sc.engine.kind, "soft");  // a bare word is a string
  EXPECT_DOUBLE_EQ(sc.run.cpp, 12.5);
  EXPECT_DOUBLE_EQ(*sc.box.L_over_sigma12, 9.0);
  EXPECT_FALSE(sc.run.rescale);
}

// An integer beyond 64 bits in a --set is a number TOML cannot hold, said so with the override
// named, not a bare word (taken as a string it was "must be an integer, got string"); other
// words that are not TOML stay strings (output.file=1run.h5 is a file name).
TEST(Scene, OverrideIntegerBeyond64BitsIsNamed) {
  for (const std::string v : {"99999999999999999999", "-99999999999999999999", "+99999999999999999999"}) {
    try {
      parse_scene(kBase, "t", {"run.seed=" + v});
      ADD_FAILURE() << v << " accepted";
    } catch (const granmix::core::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("--set run.seed=" + v + ": "), std::string::npos) << msg;
      EXPECT_NE(msg.find("not representable in 64 bits"), std::string::npos) << msg;
    }
  }
  EXPECT_EQ(parse_scene(kBase, "t", {"output.file=1run.h5"}).output.file, "1run.h5");
}

TEST(Scene, GeneralFormThreeSpecies) {
  const auto sc = parse_scene(R"(
[mixture]
masses = [1.0, 2.0, 3.0]
diameters = [1.0, 1.5, 2.0]
fractions = [0.2, 0.3, 0.5]
alpha = [[0.9, 0.8, 0.7], [0.8, 0.9, 0.85], [0.7, 0.85, 0.95]]
phi = 0.15
[box]
N = 1000
)", "t");
  EXPECT_EQ(sc.mixture.species(), 3);
  EXPECT_DOUBLE_EQ(sc.mixture.alpha_ij(2, 1), 0.85);
  EXPECT_EQ(*sc.box.N, 1000);
}

TEST(Scene, RoundTripIsExact) {
  const auto a = parse_scene(kBase, "t", {"mixture.alpha22=0.123456789012345678", "engine.overlap=0.003"});
  const std::string text = granmix::io::scene_to_toml(a);
  const auto b = parse_scene(text, "roundtrip");
  EXPECT_EQ(a.mixture.mass, b.mixture.mass);
  EXPECT_EQ(a.mixture.diameter, b.mixture.diameter);
  EXPECT_EQ(a.mixture.fraction, b.mixture.fraction);
  EXPECT_EQ(a.mixture.alpha, b.mixture.alpha);  // bit-identical: max_digits10 printing
  EXPECT_EQ(a.mixture.phi, b.mixture.phi);
  EXPECT_EQ(*a.box.L_over_sigma12, *b.box.L_over_sigma12);
  EXPECT_EQ(a.engine.overlap, b.engine.overlap);
  EXPECT_EQ(a.run.seed, b.run.seed);
  EXPECT_EQ(a.run.cpp, b.run.cpp);
  EXPECT_EQ(granmix::io::scene_to_toml(b), text);
}

TEST(SceneErrors, UnknownKeyWithSuggestion) {
  const auto m = error_of(kBase + "\n[engine]\nknd = \"soft\"\n");
  EXPECT_TRUE(mentions(m, "unknown key engine.knd"));
  EXPECT_TRUE(mentions(m, "did you mean engine.kind?"));
  EXPECT_TRUE(mentions(m, "test.toml:15:"));  // line of the offending key (kBase starts with a newline)
}

TEST(SceneErrors, KeyInWrongSectionIsPointedTo) {
  const auto m = error_of(kBase, {"mixture.cpp=10"});
  EXPECT_TRUE(mentions(m, "unknown key mixture.cpp"));
  EXPECT_TRUE(mentions(m, "did you mean run.cpp?"));
}

TEST(SceneErrors, UnknownSection) {
  EXPECT_TRUE(mentions(error_of(kBase + "\n[enigne]\nkind = \"soft\"\n"), "did you mean [engine]?"));
}

TEST(SceneErrors, WrongType) {
  const auto m = error_of(kBase, {"run.cpp=\"ten\""});
  EXPECT_TRUE(mentions(m, "run.cpp must be a number"));
  EXPECT_TRUE(mentions(error_of(kBase, {"run.seed=1.5"}), "run.seed must be an integer"));
  EXPECT_TRUE(mentions(error_of(kBase, {"run.rescale=1"}), "run.rescale must be true or false"));
}

TEST(SceneErrors, AlphaOutOfRange) {
  for (const char* v : {"0", "-0.1", "1.01"}) {
    const auto m = error_of(kBase, {std::string("mixture.alpha=") + v});
    EXPECT_TRUE(mentions(m, "mixture.alpha = ")) << v;
    EXPECT_TRUE(mentions(m, "(0, 1]")) << v;
  }
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.alpha12=1.5"}), "mixture.alpha12 = 1.5"));
}

TEST(SceneErrors, PhiOutOfRange) {
  // 1e-200: below the numeric floor 1e-100 (core::kPhiMin: the theory's viscosity system
  // underflows to singular there); 1e-100 itself is accepted.
  for (const char* v : {"0", "-0.2", "0.64", "0.7", "1e-200"}) {
    const auto m = error_of(kBase, {std::string("mixture.phi=") + v});
    EXPECT_TRUE(mentions(m, "mixture.phi = ")) << v;
    EXPECT_TRUE(mentions(m, "[1e-100, 0.64)")) << v;
    EXPECT_TRUE(mentions(m, "random close packing")) << v;
  }
}

TEST(SceneErrors, FractionsMustSumToOne) {
  const auto m = error_of(R"(
[mixture]
masses = [1.0, 2.0]
diameters = [1.0, 1.0]
fractions = [0.3, 0.6]
alpha = 0.9
phi = 0.1
[box]
N = 100
)");
  EXPECT_TRUE(mentions(m, "mixture.fractions sum to 0.9"));
  // the theory module's tolerance, 1e-10: a sum off by 1e-10..1e-9 passed the scene and was then
  // refused by the theory as "enskog: fraction (sum)", without the key's name
  const std::string three = R"(
[mixture]
masses = [1.0, 2.0, 3.0]
diameters = [1.0, 1.0, 1.0]
fractions = [0.1, 0.3, 0.6000000001]
alpha = 0.9
phi = 0.1
[box]
N = 100
)";
  EXPECT_TRUE(mentions(error_of(three), "must sum to 1 (within 1e-10)"));
  EXPECT_EQ(error_of(three, {"mixture.fractions=[0.1, 0.3, 0.60000000001]"}), "no error");
}

TEST(SceneErrors, NonPositiveMassesAndDiameters) {
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.mass_ratio=0"}), "mixture.mass_ratio = 0"));
  EXPECT_TRUE(mentions(error_of(kBase, {"mixture.size_ratio=-2"}), "mixture.size_ratio = -2"));
  const std::string general = R"(
[mixture]
masses = [1.0, -2.0]
diameters = [1.0, 1.0]
fractions = [0.5, 0.5]
alpha = 0.9
phi = 0.1
[box]
N = 100
)";
  EXPECT_TRUE(mentions(error_of(general), "mixture.masses[1] = -2"));
  EXPECT_TRUE(mentions(error_of(general, {"mixture.masses=[1.0, 1.0]", "mixture.diameters=[0.0, 1.0]"}),
                       "mixture.diameters[0] = 0"));
}

TEST(SceneErrors, TooFewParticles) {
  EXPECT_TRUE(mentions(error_of(kBase, {"box.L_over_sigma12=-1"}), "box.L_over_sigma12 = -1"));
  EXPECT_TRUE(mentions(error_of(kBase, {"box.L_over_sigma12=0"}), "box.L_over_sigma12 = 0 is outside the allowed range (0, inf)"));
  const auto m = error_of(R"(
[mixture]
x1 = 0.5
phi = 0.2
alpha = 0.8
[box]
N = 1
)");
  EXPECT_TRUE(mentions(m, "box.N = 1"));
  EXPECT_TRUE(mentions(m, "[2, 2147483647]"));
}

TEST(SceneErrors, BoxNeedsExactlyOneSize) {
  std::string two = kBase;  // a file that gives two sizes
  two.replace(two.find("L_over_sigma12 = 8.0"), 20, "L_over_sigma12 = 8.0\nN = 100");
  EXPECT_TRUE(mentions(error_of(two), "exactly one of box.L_over_sigma12, box.N"));
}

// A --set of one box size replaces the scene's (the box has one size); the last one given wins.
TEST(Scene, SetOfABoxSizeReplacesTheScenes) {
  const auto n = parse_scene(kBase, "t", {"box.N=100"});
  EXPECT_EQ(n.box.N, 100);
  EXPECT_FALSE(n.box.L_over_sigma12.has_value());
  const auto v = parse_scene(kBase, "t", {"box.N=100", "box.L_over_L_vortex=0.5"});
  EXPECT_FALSE(v.box.N.has_value());
  EXPECT_DOUBLE_EQ(*v.box.L_over_L_vortex, 0.5);
  EXPECT_DOUBLE_EQ(*parse_scene(kBase, "t", {"box.L_over_sigma12=9"}).box.L_over_sigma12, 9.0);
}

TEST(SceneErrors, MalformedTomlReportsLineAndColumn) {
  const auto m = error_of("[mixture]\nx1 = 0.5\nphi = = 0.2\n");
  EXPECT_TRUE(mentions(m, "test.toml:3:"));
  EXPECT_TRUE(mentions(m, "malformed TOML"));
}

TEST(SceneErrors, MissingRequired) {
  EXPECT_TRUE(mentions(error_of("[mixture]\nx1 = 0.5\nalpha = 0.9\n[box]\nN = 10\n"), "mixture.phi is required"));
  EXPECT_TRUE(mentions(error_of("[mixture]\nx1 = 0.5\nphi = 0.1\n[box]\nN = 10\n"), "mixture.alpha11 is required"));
}

TEST(SceneErrors, EngineKindAndOverrideSyntax) {
  EXPECT_TRUE(mentions(error_of(kBase, {"engine.kind=lattice"}), "allowed values: \"event\", \"soft\""));
  EXPECT_TRUE(mentions(error_of(kBase, {"engine.simd=avx2"}), "allowed values: \"auto\", \"avx512\", \"sse2\""));
  EXPECT_TRUE(mentions(error_of(kBase, {"engine.kind"}), "expected section.key=value"));
  EXPECT_TRUE(mentions(error_of(kBase, {"engine.steps_per_contact=3"}), "engine.steps_per_contact = 3"));
}

TEST(Scene, EditDistance) {
  EXPECT_EQ(granmix::io::edit_distance("kind", "knd"), 1u);
  EXPECT_EQ(granmix::io::edit_distance("", "abc"), 3u);
  EXPECT_EQ(granmix::io::edit_distance("phi", "phi"), 0u);
}
