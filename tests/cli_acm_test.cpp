// `pickplan robot acm` end to end.
#include <gtest/gtest.h>

#include <fstream>

#include "test_support.hpp"

namespace pickplan::testing {
namespace {

TEST(CliAcm, PandaSrdf) {
  PICKPLAN_REQUIRE_SHARED_DATA();
  const std::string urdf = quote(shared_data() / "robots/panda/panda.urdf");
  const auto r = run_cli("robot acm " + urdf + " --samples 300 --seed 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("<robot name=\"panda\">"), std::string::npos);
  EXPECT_NE(r.out.find("link1=\"panda_link0\" link2=\"panda_link1\" reason=\"Adjacent\""),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("300 samples, seed 4"), std::string::npos);
  EXPECT_EQ(r.err, "");  // no progress line when stderr is not a terminal
  EXPECT_EQ(run_cli("robot acm " + urdf + " --samples 300 --seed 4").out, r.out);
}

TEST(CliAcm, BadInput) {
  ScopedTempDir d;
  EXPECT_EQ(run_cli("robot acm " + quote(d.path / "missing.urdf")).exit_code, 2);
  PICKPLAN_REQUIRE_SHARED_DATA();
  const auto r =
      run_cli("robot acm " + quote(shared_data() / "robots/panda/panda.urdf") + " --samples 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--samples"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("robot acm").exit_code, 2);
}

}  // namespace
}  // namespace pickplan::testing
