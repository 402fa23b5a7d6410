#include "worker/engine/byte_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

namespace dem {
namespace {

TEST(ByteIoTest, BytesAndFileGiveTheSameEncodingAndReadBack) {
  const std::vector<double> v{1.5, -2.25, 1e-300};
  ByteWriter mem;
  mem.Put<int32_t>(-7);
  mem.PutVec(v);
  mem.PutString("resume");
  ASSERT_TRUE(mem.ok());
  EXPECT_EQ(mem.bytes().size(), 4u + 8u + 3u * 8u + 8u + 6u);

  FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ByteWriter fw(f);
  fw.Put<int32_t>(-7);
  fw.PutVec(v);
  fw.PutString("resume");
  ASSERT_TRUE(fw.ok());
  std::rewind(f);
  std::string from_file(mem.bytes().size() + 1, '\0');
  from_file.resize(std::fread(from_file.data(), 1, from_file.size(), f));
  EXPECT_EQ(from_file, mem.bytes());

  for (int source = 0; source < 2; ++source) {
    std::rewind(f);
    ByteReader r = source == 0 ? ByteReader(mem.bytes()) : ByteReader(f);
    int32_t i = 0;
    std::vector<double> w;
    std::string s;
    r.Get(i);
    r.GetVec(w, 3);
    r.GetString(s);
    EXPECT_TRUE(r.ok()) << "source " << source;
    EXPECT_TRUE(r.at_end()) << "source " << source;
    EXPECT_EQ(i, -7);
    EXPECT_EQ(w, v);
    EXPECT_EQ(s, "resume");
  }
  std::fclose(f);
}

TEST(ByteIoTest, FileReaderStartsWhereTheFileStands) {
  // Reading from the middle of a file: its size limit is what is left after that point.
  FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ByteWriter w(f);
  w.Put<uint32_t>(0xABCD);
  w.PutArray(std::vector<int16_t>{5, 6, 7}.data(), 3);
  ASSERT_TRUE(w.ok());
  std::fseek(f, 4, SEEK_SET);
  ByteReader r(f);
  std::vector<int16_t> got;
  r.GetArray(got, 3);
  EXPECT_TRUE(r.ok());
  EXPECT_TRUE(r.at_end());
  EXPECT_EQ(got, (std::vector<int16_t>{5, 6, 7}));
  std::fseek(f, 4, SEEK_SET);
  ByteReader past(f);
  past.GetArray(got, 4);  // one element more than is left
  EXPECT_FALSE(past.ok());
  std::fclose(f);
}

TEST(ByteIoTest, CountsBeyondTheInputFailWithoutAllocating) {
  // A count of 2^60 elements in a 16-byte input: the read fails, the vector stays empty.
  ByteWriter w;
  w.Put<uint64_t>(uint64_t{1} << 60);
  w.Put<double>(1.0);
  std::vector<double> v;
  ByteReader r(w.bytes());
  r.GetVec(v);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(v.empty());

  std::string s;
  ByteReader rs(w.bytes());
  rs.GetString(s);
  EXPECT_FALSE(rs.ok());
  EXPECT_TRUE(s.empty());

  // A length other than the one expected fails too, as does reading past the end.
  ByteWriter two;
  two.PutVec(std::vector<int>{1, 2});
  ByteReader rl(two.bytes());
  std::vector<int> got;
  rl.GetVec(got, 3);
  EXPECT_FALSE(rl.ok());
  ByteReader re(two.bytes());
  re.GetVec(got, 2);
  int extra = 0;
  re.Get(extra);
  EXPECT_FALSE(re.ok());
}

}  // namespace
}  // namespace dem
