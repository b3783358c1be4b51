// Extending pickplan from outside the library: a grasp candidate generator and a hand kind,
// each added with one registry line, then used by name like the built-in ones.
// docs/EXTENDING.md shows the code between the example markers; ExtendingDoc checks that every
// C++ block of that guide appears in this file as it stands.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/primitives.hpp"
#include "pickplan/grasp/generator.hpp"
#include "pickplan/hand/hand_model.hpp"
#include "test_support.hpp"

// [extending example: generator]
namespace toy {

using namespace pickplan;
using Vec3 = Eigen::Vector3d;

/// A toy grasp planner: the object's bounding-box centre, approached along ±x, ±y and ±z, each
/// with `rolls` rolls evenly spread over a half turn.
class AxisGenerator final : public grasp::CandidateGenerator {
 public:
  struct Settings {
    int rolls = 2;  ///< rolls per approach direction (≥ 1)
  };
  explicit AxisGenerator(const Settings& s) : CandidateGenerator("toy-axes"), s_(s) {
    if (s.rolls < 1) throw InputError("planner 'toy-axes': rolls must be at least 1");
  }
  std::string settings_json() const override {
    return "{\"rolls\":" + std::to_string(s_.rolls) + "}";
  }

 protected:
  void do_prepare(const grasp::ObjectContext& object, const hand::HandModel&, std::uint64_t,
                  const Deadline&) override {
    centre_ = object.mesh.bounds().center();
    next_ = 0;
  }
  bool do_next(grasp::GraspCandidate& c) override {
    if (next_ >= 6 * s_.rolls) return false;
    const int direction = next_ / s_.rolls, roll = next_ % s_.rolls;
    ++next_;
    Vec3 approach = Vec3::Zero();
    approach[direction / 2] = direction % 2 == 0 ? 1.0 : -1.0;
    c.grasp_type = "power_parallel";
    c.start_point = centre_;
    c.approach = approach;
    c.roll = M_PI * roll / s_.rolls;
    c.preshape.clear();  // the hand's default
    c.depth = 0;         // the TCP at the centre; the driver slides the hand back until free
    return true;
  }

 private:
  Settings s_;
  Vec3 centre_ = Vec3::Zero();
  int next_ = 0;
};

// The registry line:
const bool kToyGenerator =
    (grasp::register_generator("toy-axes", grasp::generator_factory<AxisGenerator>()), true);

}  // namespace toy
// [end of example]

// [extending example: hand]
namespace toy {

// A parallel jaw 5 cm wide: a palm box and two box pads on prismatic joints (the second a mimic
// of the first), the TCP between the fingertips, z the approach and y the closing axis.
constexpr const char* kToyJawUrdf = R"(<robot name="toy_jaw">
  <link name="palm">
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.04 0.12 0.04"/></geometry></collision>
  </link>
  <link name="left_pad">
    <collision><origin xyz="0 0.005 0.02"/><geometry><box size="0.016 0.01 0.04"/></geometry></collision>
  </link>
  <link name="right_pad">
    <collision><origin xyz="0 -0.005 0.02"/><geometry><box size="0.016 0.01 0.04"/></geometry></collision>
  </link>
  <joint name="pad_joint" type="prismatic">
    <parent link="palm"/><child link="left_pad"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 1 0"/><limit lower="0" upper="0.025" velocity="0.1" effort="20"/>
  </joint>
  <joint name="pad_joint_mimic" type="prismatic">
    <parent link="palm"/><child link="right_pad"/>
    <origin xyz="0 0 0.04"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.025" velocity="0.1" effort="20"/>
    <mimic joint="pad_joint"/>
  </joint>
</robot>)";

/// The toy jaw's model, built in code (a shipped hand is a hand YAML beside its URDF instead).
hand::HandModel make_toy_jaw() {
  hand::HandModel h;
  h.name = "toy_jaw";
  h.kinematics = robot::parse_urdf(kToyJawUrdf, "toy_jaw.urdf", {});
  h.palm_link = h.kinematics.find_link("palm");
  h.tcp = hand::Pose::Identity();
  h.tcp.translation() = hand::Vec3(0, 0, 0.07);
  const int pad = h.kinematics.joints[h.kinematics.find_joint("pad_joint")].q_index;
  h.closing = {{pad, "pad_joint", -1, 1}};  // closing decreases the opening
  h.preshapes["open"] = {0.025};
  h.preshape_semantics["open"] = {};
  h.max_aperture = 0.05;
  h.friction = 0.5;
  return h;
}

// The registry line:
const bool kToyHand = (hand::register_hand("toy_jaw", make_toy_jaw), true);

}  // namespace toy
// [end of example]

namespace pickplan {
namespace {

// A box 3 × 3 × 3 cm: fits the toy jaw's 5 cm along every axis.
const grasp::ObjectContext& cube() {
  static const grasp::ObjectContext ctx(geometry::make_box(Eigen::Vector3d(0.03, 0.03, 0.03)));
  return ctx;
}

TEST(Extending, TheToyGeneratorAndHandAreKnownByName) {
  ASSERT_TRUE(toy::kToyGenerator && toy::kToyHand);
  const auto planners = grasp::generator_names();
  EXPECT_NE(std::find(planners.begin(), planners.end(), "toy-axes"), planners.end());
  EXPECT_EQ(planners.front(), "surface-normal");  // the built-in ones first
  const auto hands = hand::hand_names();
  EXPECT_NE(std::find(hands.begin(), hands.end(), "toy_jaw"), hands.end());
  EXPECT_NE(std::find(hands.begin(), hands.end(), "franka_hand"), hands.end());
  EXPECT_EQ(hand::load_hand_by_name("toy_jaw").max_aperture, 0.05);
}

TEST(Extending, TheToyGeneratorPlansForceClosureGraspsWithTheToyHand) {
  const hand::HandModel jaw = hand::load_hand_by_name("toy_jaw");
  grasp::PlanSettings s;
  s.n = 100;
  s.budget_s = 10;
  const auto r = grasp::plan_grasps("toy-axes", cube(), jaw, s);
  EXPECT_EQ(r.planner, "toy-axes");
  EXPECT_EQ(r.hand, "toy_jaw");
  EXPECT_EQ(r.candidates, 12);             // 6 directions × 2 rolls (the default settings)
  EXPECT_EQ(r.status, Status::kNoResult);  // the generator ran dry before n
  // Rolls 0° and 90° about each axis close across a pair of opposite faces: every candidate
  // holds; distinct are the 1 cm / 15° different poses.
  EXPECT_EQ(r.force_closure, 12);
  EXPECT_GE(r.distinct_fc, 6);
  EXPECT_EQ(r.settings_json, "{\"rolls\":2}");
  for (const auto& g : r.grasps) EXPECT_TRUE(g.quality.force_closure);
}

TEST(Extending, TheToyGeneratorTakesItsTypedSettings) {
  auto gen = grasp::make_generator("toy-axes", toy::AxisGenerator::Settings{.rolls = 1});
  EXPECT_EQ(gen->settings_json(), "{\"rolls\":1}");
  grasp::PlanSettings s;
  const auto r = grasp::plan_grasps(*gen, cube(), hand::load_hand_by_name("toy_jaw"), s);
  EXPECT_EQ(r.candidates, 6);
  EXPECT_NE(testing::input_error_of([] {
              grasp::make_generator("toy-axes", toy::AxisGenerator::Settings{.rolls = 0});
            }).find("rolls must be at least 1"),
            std::string::npos);
  // Settings of another generator's type are an input error naming the planner.
  EXPECT_NE(testing::input_error_of([] {
              grasp::make_generator("toy-axes", grasp::PlanSettings{});
            }).find("planner 'toy-axes'"),
            std::string::npos);
}

TEST(Extending, UnknownNamesSuggestTheRegisteredOnes) {
  EXPECT_NE(testing::input_error_of([] {
              grasp::make_generator("toy-axis");
            }).find("did you mean 'toy-axes'"),
            std::string::npos);
  EXPECT_NE(testing::input_error_of([] {
              hand::load_hand_by_name("toy_jav");
            }).find("did you mean 'toy_jaw'"),
            std::string::npos);
  // A name is registered once, and a shipped hand's name is taken.
  EXPECT_THROW(
      grasp::register_generator("toy-axes", grasp::generator_factory<toy::AxisGenerator>()),
      InputError);
  EXPECT_THROW(grasp::register_generator("medial", grasp::generator_factory<toy::AxisGenerator>()),
               InputError);
  EXPECT_THROW(hand::register_hand("franka_hand", toy::make_toy_jaw), InputError);
  EXPECT_THROW(hand::register_hand("toy_jaw", toy::make_toy_jaw), InputError);
}

// Every ```cpp block of docs/EXTENDING.md, as it stands in this file.
TEST(ExtendingDoc, EveryCodeBlockOfTheGuideIsInThisTest) {
  auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string doc = read(testing::kSrc / "docs/EXTENDING.md");
  const std::string self = read(testing::kSrc / "tests/extending_test.cpp");
  ASSERT_FALSE(doc.empty());
  ASSERT_FALSE(self.empty());
  int blocks = 0;
  for (std::size_t at = doc.find("```cpp\n"); at != std::string::npos;
       at = doc.find("```cpp\n", at)) {
    at += 7;
    const std::size_t end = doc.find("```", at);
    ASSERT_NE(end, std::string::npos) << "unterminated ```cpp block";
    const std::string block = doc.substr(at, end - at);
    EXPECT_NE(self.find(block), std::string::npos)
        << "docs/EXTENDING.md shows code that tests/extending_test.cpp does not hold:\n"
        << block;
    ++blocks;
    at = end + 3;
  }
  EXPECT_EQ(blocks, 2);
}

}  // namespace
}  // namespace pickplan
