#include "core/io/content_hash.h"

#include <gtest/gtest.h>

#include <string>

namespace motiondb {
namespace {

bool IsLowerHex(const std::string& s) {
  return s.find_first_not_of("0123456789abcdef") == std::string::npos;
}

TEST(ContentHashTest, Sha256Vectors) {
  // FIPS 180-2 / NIST examples.
  EXPECT_EQ(ContentHash(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(ContentHash("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(ContentHash("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(ContentHashTest, DifferentInputsGiveDifferent64HexDigitHashes) {
  const std::string a = ContentHash("ab");
  const std::string b = ContentHash("ba");
  const std::string nul = ContentHash(std::string("\0", 1));
  for (const std::string& h : {a, b, nul}) {
    EXPECT_EQ(h.size(), 64u) << h;
    EXPECT_TRUE(IsLowerHex(h)) << h;
  }
  EXPECT_NE(a, b);
  EXPECT_NE(a, nul);
  EXPECT_NE(ContentHash(std::string(1 << 20, 'x')),
            ContentHash(std::string(1 << 20, 'x') + "y"));
}

TEST(ContentHashTest, UploadHashCoversSkeletonThenMotion) {
  EXPECT_EQ(UploadContentHash("amc bytes", ""), ContentHash("amc bytes"));
  EXPECT_EQ(UploadContentHash("amc bytes", "asf bytes"),
            ContentHash("asf bytesamc bytes"));
  EXPECT_NE(UploadContentHash("amc bytes", "asf bytes"),
            UploadContentHash("amc bytes", "other asf"));
}

TEST(ContentHashTest, LegacyFnv1a64Vectors) {
  EXPECT_EQ(LegacyContentHash(""), "cbf29ce484222325");
  EXPECT_EQ(LegacyContentHash("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(LegacyContentHash("foobar"), "85944171f73967e8");
  EXPECT_EQ(LegacyContentHash(std::string("\0", 1)), "af63bd4c8601b7df");
  EXPECT_NE(LegacyContentHash("ab"), LegacyContentHash("ba"));
  EXPECT_EQ(LegacyUploadContentHash("bar", "foo"), LegacyContentHash("foobar"));
  EXPECT_EQ(LegacyUploadContentHash("foobar", ""), LegacyContentHash("foobar"));
}

}  // namespace
}  // namespace motiondb
