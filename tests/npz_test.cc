// The .npz writer (common/npz.h) byte by byte; python/tests/test_export.py has numpy read it.

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/npz.h"

namespace rlc {
namespace {

std::uint32_t U32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}
std::uint16_t U16(const std::string& s, std::size_t at) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(s[at]) | (static_cast<unsigned char>(s[at + 1]) << 8));
}

TEST(NpzTest, Crc32IsZipsCrc) {
  EXPECT_EQ(Crc32("123456789"), 0xcbf43926u);  // the standard check value of CRC-32
  EXPECT_EQ(Crc32(""), 0u);
}

TEST(NpzTest, ArraysAreNpyFilesInAStoredZip) {
  NpzWriter npz;
  npz.AddDoubles("x", {2, 3}, {1, 2, 3, 4, 5, 6.5});
  npz.AddIntegers("k", {}, {7});
  npz.AddStrings("names", {"a", "héllo"});
  const std::string zip = npz.Bytes();

  // The end of the central directory: three entries.
  const std::size_t end = zip.size() - 22;
  ASSERT_EQ(U32(zip, end), 0x06054b50u);
  EXPECT_EQ(U16(zip, end + 10), 3);
  const std::size_t directory = U32(zip, end + 16);
  ASSERT_EQ(U32(zip, directory), 0x02014b50u);

  // The first file: a local header, then x.npy stored as it is.
  ASSERT_EQ(U32(zip, 0), 0x04034b50u);
  EXPECT_EQ(U16(zip, 8), 0);  // stored
  const std::uint32_t size = U32(zip, 18);
  EXPECT_EQ(U32(zip, 22), size);
  const std::uint16_t name_length = U16(zip, 26);
  EXPECT_EQ(zip.substr(30, name_length), "x.npy");
  const std::string npy = zip.substr(30 + name_length, size);
  EXPECT_EQ(U32(zip, 14), Crc32(npy));
  EXPECT_EQ(npy.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const std::uint16_t header_length = U16(npy, 8);
  EXPECT_EQ((10 + header_length) % 64, 0);  // the data is aligned
  const std::string header = npy.substr(10, header_length);
  EXPECT_EQ(header.rfind("{'descr': '<f8', 'fortran_order': False, 'shape': (2,3), }", 0), 0u) << header;
  EXPECT_EQ(header.back(), '\n');
  ASSERT_EQ(npy.size(), 10u + header_length + 6 * 8);
  double last = 0;
  std::memcpy(&last, npy.data() + npy.size() - 8, 8);  // little-endian, as this machine
  EXPECT_EQ(last, 6.5);

  EXPECT_NE(zip.find("'descr': '<i8', 'fortran_order': False, 'shape': ()"), std::string::npos);
  EXPECT_NE(zip.find("'descr': '<U5', 'fortran_order': False, 'shape': (2,)"), std::string::npos);
}

TEST(NpzTest, ValuesThatDoNotFillTheShapeAreRefused) {
  NpzWriter npz;
  EXPECT_THROW(npz.AddDoubles("x", {2, 2}, {1, 2, 3}), std::invalid_argument);
}

}  // namespace
}  // namespace rlc
