// docs/porting.md stays true: its `sh` blocks run in order, as a reader would
// paste them at the repository's root, with T the command under test and W a
// fresh folder; each must succeed, the wrong arm root must be refused with the
// suggestion the guide shows, and both plans must validate.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>
#include <string>

#include "testutil.hpp"

using teamgrasp::test::read_file;
using teamgrasp::test::source_path;

TEST(PortingGuide, CommandsRunAsWritten) {
  const std::string guide = read_file(source_path("docs/porting.md"));
  ASSERT_FALSE(guide.empty());
  std::istringstream in(guide);
  std::string line, script = "set -euo pipefail\n";
  bool inside = false;
  int blocks = 0;
  while (std::getline(in, line)) {
    if (!inside && line == "```sh") {
      inside = true;
      ++blocks;
      script += "echo '--- block " + std::to_string(blocks) + "'\n";
    } else if (inside && line.rfind("```", 0) == 0) {
      inside = false;
    } else if (inside) {
      script += line + "\n";
    }
  }
  ASSERT_FALSE(inside) << "an unclosed sh block";
  EXPECT_GE(blocks, 7);
  const std::string dir = teamgrasp::test::make_temp_dir("porting");
  teamgrasp::test::write_text(dir + "/guide.sh", script);
  const std::string cli = teamgrasp::test::cli_path();
  const std::string cmd = "cd '" + source_path("") + "' && T='" + cli + "' W='" + dir + "/work' bash '" + dir +
                          "/guide.sh' > '" + dir + "/out.txt' 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string out = read_file(dir + "/out.txt");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("set the arm root to \"base_link\", the link above it"), std::string::npos) << out;
  EXPECT_NE(out.find("check exited with 2"), std::string::npos) << out;
  EXPECT_NE(out.find("progress   stage 1: grasps"), std::string::npos) << out;
  std::size_t valid = 0;
  for (std::size_t at = out.find("\nvalid\n"); at != std::string::npos; at = out.find("\nvalid\n", at + 1)) ++valid;
  EXPECT_EQ(valid, 2u) << out;
  EXPECT_NE(read_file(dir + "/work/precompute.log").find("progress   stage 4: pair tables"), std::string::npos);
}
