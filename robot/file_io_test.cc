#include "robot/file_io.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>

namespace omnimerge {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

std::string WriteGzip(const std::string& name, const std::string& text) {
  const std::string path = TempPath(name);
  gzFile f = gzopen(path.c_str(), "wb");
  EXPECT_NE(f, nullptr);
  EXPECT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
  EXPECT_EQ(gzclose(f), Z_OK);
  return path;
}

std::vector<std::string> AllLines(TextLines& lines) {
  std::vector<std::string> out;
  for (std::string line; lines.Next(&line);) out.push_back(line);
  return out;
}

TEST(Crc32, MatchesTheStandardCheckValueAndChains) {
  const std::string s = "123456789";
  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(s.data()), s.size());
  EXPECT_EQ(Crc32(bytes), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(Crc32(bytes.subspan(4), Crc32(bytes.first(4))), 0xCBF43926u);
}

// Lines longer than the reader's buffer (a ROBOTLASER1 line of 1081 ranges
// and remissions is about 20 kB), a last line without '\n', empty lines.
TEST(TextLines, ReadsPlainAndGzipFilesAlike) {
  const std::string long_line(50000, 'x');
  const std::string text = "first\n\n" + long_line + "\nlast without newline";
  const std::vector<std::string> want = {"first", "", long_line, "last without newline"};
  const std::string plain = TempPath("omnimerge_text_lines.txt");
  std::ofstream(plain) << text;
  for (const std::string& path : {plain, WriteGzip("omnimerge_text_lines.txt.gz", text)}) {
    auto lines = TextLines::Open(path);
    ASSERT_TRUE(lines.ok()) << lines.status().message();
    EXPECT_EQ(lines->compressed(), path != plain);
    EXPECT_EQ(AllLines(*lines), want) << path;
    EXPECT_TRUE(lines->status().ok()) << lines->status().message();
    EXPECT_EQ(lines->line_number(), 4);
    auto whole = ReadTextFile(path);
    ASSERT_TRUE(whole.ok());
    EXPECT_EQ(*whole, text + "\n");
  }
}

TEST(TextLines, ACutShortGzipFileIsAnErrorNamingTheFileNotAShorterLog) {
  std::string text;
  for (int i = 0; i < 20000; ++i) text += "ODOM " + std::to_string(i) + " 0 0 0 0 0 1.0 host 1.0\n";
  const std::string whole = WriteGzip("omnimerge_cut.gz", text);
  auto bytes = ReadFileBytes(whole);
  ASSERT_TRUE(bytes.ok());
  bytes->resize(bytes->size() / 2);  // a download cut short
  const std::string cut = TempPath("omnimerge_cut_short.gz");
  ASSERT_TRUE(WriteFileAtomically(cut, *bytes).ok());
  auto lines = TextLines::Open(cut);
  ASSERT_TRUE(lines.ok());
  const std::vector<std::string> read = AllLines(*lines);
  EXPECT_LT(read.size(), 20000u);
  ASSERT_FALSE(lines->status().ok());
  EXPECT_EQ(lines->status().code(), StatusCode::kDataLoss);
  const std::string& why = lines->status().message();
  ASSERT_NE(why.find(cut), std::string::npos) << why;
  EXPECT_EQ(why.find(cut, why.find(cut) + 1), std::string::npos) << why;  // named once (zlib names it too)
  EXPECT_FALSE(ReadTextFile(cut).ok());
  // A corrupt byte in the middle: the CRC or the stream says so.
  auto corrupt = ReadFileBytes(whole);
  ASSERT_TRUE(corrupt.ok());
  (*corrupt)[corrupt->size() / 2] ^= 0xFF;
  ASSERT_TRUE(WriteFileAtomically(cut, *corrupt).ok());
  EXPECT_FALSE(ReadTextFile(cut).ok());
}

TEST(TextLines, AMissingFileIsNotFound) {
  auto lines = TextLines::Open(TempPath("omnimerge_no_such_file.txt"));
  ASSERT_FALSE(lines.ok());
  EXPECT_EQ(lines.status().code(), StatusCode::kNotFound);
  EXPECT_FALSE(TextLines::Open(::testing::TempDir()).ok());  // a folder
}

}  // namespace
}  // namespace omnimerge
