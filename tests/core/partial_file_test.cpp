#include "magvis/core/partial_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace magvis {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void put(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
}

class PartialFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("magvis_partial_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  std::string dir_;
};

// GIVEN a file written through a partial stream WHEN it is destroyed without
// commit THEN neither the final name nor the partial one exists.
TEST_F(PartialFileTest, DestroyedWithoutCommitLeavesNoFile) {
  {
    PartialOfstream f;
    ASSERT_TRUE(f.open(path("a.csv")).ok());
    f << "t_s,x\n" << 1.5 << ',' << 2 << '\n';
    EXPECT_TRUE(fs::exists(path("a.csv.partial")));
    EXPECT_FALSE(fs::exists(path("a.csv")));
  }
  EXPECT_FALSE(fs::exists(path("a.csv")));
  EXPECT_FALSE(fs::exists(path("a.csv.partial")));
}

// GIVEN an existing final file WHEN a new one is written THEN the old content
// stays until commit, and commit replaces it by the whole new content.
TEST_F(PartialFileTest, ExistingFileUntouchedUntilCommitThenReplaced) {
  put(path("s.json"), "old\n");
  PartialOfstream f;
  ASSERT_TRUE(f.open(path("s.json")).ok());
  f << "new";
  f.stream().flush();
  EXPECT_EQ(slurp(path("s.json")), "old\n");
  EXPECT_EQ(slurp(path("s.json.partial")), "new");
  ASSERT_TRUE(f.commit().ok());
  EXPECT_EQ(slurp(path("s.json")), "new");
  EXPECT_FALSE(fs::exists(path("s.json.partial")));
}

// A PartialFile of a file another writer fills (HDF5, GDAL): commit renames,
// keep() leaves the partial under its name, a stale partial is removed first.
TEST_F(PartialFileTest, CommitRenamesKeepLeavesThePartialAndAStalePartialIsRemoved) {
  put(path("f.h5.partial"), "stale");
  {
    PartialFile p(path("f.h5"));
    EXPECT_EQ(p.partialPath(), path("f.h5.partial"));
    EXPECT_FALSE(fs::exists(path("f.h5.partial")));
    put(p.partialPath(), "data");
    ASSERT_TRUE(p.commit().ok());
    EXPECT_TRUE(p.committed());
  }
  EXPECT_EQ(slurp(path("f.h5")), "data");
  {
    PartialFile p(path("g.h5"));
    put(p.partialPath(), "half");
    p.keep();
  }
  EXPECT_EQ(slurp(path("g.h5.partial")), "half");
  EXPECT_FALSE(fs::exists(path("g.h5")));
  {
    PartialFile a(path("m.h5"));
    put(a.partialPath(), "moved");
    PartialFile b = std::move(a);  // the moved-from one does not remove it
  }
  EXPECT_FALSE(fs::exists(path("m.h5.partial")));
}

TEST_F(PartialFileTest, WriteFailuresNameTheFile) {
  PartialOfstream f;
  const auto r = f.open(path("no/such/dir/x.csv"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no/such/dir/x.csv"), std::string::npos) << r.error().message;
  PartialFile p(path("never_written.h5"));
  const auto c = p.commit();
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("never_written.h5"), std::string::npos) << c.error().message;
  ASSERT_TRUE(writeFileAtomically(path("w.txt"), "whole\n").ok());
  EXPECT_EQ(slurp(path("w.txt")), "whole\n");
}

}  // namespace
}  // namespace magvis
