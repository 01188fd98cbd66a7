#include "common/npz.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>

namespace rlc {
namespace {

void PutLittleEndian(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xff));
}

template <typename T>
std::string RawBytes(const std::vector<T>& values) {
  std::string data;
  data.reserve(values.size() * sizeof(T));
  for (const T& v : values) {
    std::uint64_t bits = 0;
    static_assert(sizeof(T) == 8);
    std::memcpy(&bits, &v, sizeof bits);
    PutLittleEndian(data, bits, 8);
  }
  return data;
}

// UTF-8 to code points (malformed bytes become U+FFFD).
std::vector<std::uint32_t> CodePoints(const std::string& text) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    const int length = byte < 0x80 ? 1 : (byte >> 5) == 0x6 ? 2 : (byte >> 4) == 0xe ? 3 : (byte >> 3) == 0x1e ? 4 : 0;
    if (length == 0 || i + length > text.size()) {
      out.push_back(0xfffd);
      ++i;
      continue;
    }
    std::uint32_t code = length == 1 ? byte : byte & (0x7f >> length);
    bool valid = true;
    for (int k = 1; k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      valid = valid && (next >> 6) == 0x2;
      code = (code << 6) | (next & 0x3f);
    }
    out.push_back(valid ? code : 0xfffd);
    i += valid ? length : 1;
  }
  return out;
}

}  // namespace

std::uint32_t Crc32(const std::string& bytes) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xedb88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char b : bytes) crc = table[(crc ^ b) & 0xff] ^ (crc >> 8);
  return crc ^ 0xffffffffu;
}

void NpzWriter::Add(const std::string& name, const std::string& descr, const std::vector<std::size_t>& shape,
                    std::size_t count, std::string data) {
  std::size_t product = 1;
  std::string shape_text = "(";
  for (std::size_t d : shape) {
    product *= d;
    shape_text += std::to_string(d) + ",";
  }
  if (shape.size() > 1) shape_text.pop_back();  // (3,) for one axis, (3,4) for two
  shape_text += ")";
  if (product != count) throw std::invalid_argument("npz array " + name + ": its values do not fill its shape");
  std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape_text + ", }";
  // Magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple of 64
  // and ended by a newline, so that the data is aligned.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string npy = "\x93NUMPY";
  npy.push_back('\x01');
  npy.push_back('\x00');
  PutLittleEndian(npy, header.size(), 2);
  npy += header;
  npy += data;
  files_.emplace_back(name + ".npy", std::move(npy));
}

void NpzWriter::AddDoubles(const std::string& name, const std::vector<std::size_t>& shape,
                           const std::vector<double>& values) {
  Add(name, "<f8", shape, values.size(), RawBytes(values));
}

void NpzWriter::AddIntegers(const std::string& name, const std::vector<std::size_t>& shape,
                            const std::vector<std::int64_t>& values) {
  Add(name, "<i8", shape, values.size(), RawBytes(values));
}

void NpzWriter::AddBools(const std::string& name, const std::vector<std::size_t>& shape, const std::vector<bool>& values) {
  std::string data;
  for (bool v : values) data.push_back(v ? '\x01' : '\x00');
  Add(name, "|b1", shape, values.size(), std::move(data));
}

void NpzWriter::AddStrings(const std::string& name, const std::vector<std::string>& values) {
  std::vector<std::vector<std::uint32_t>> points;
  std::size_t width = 1;  // numpy has no '<U0'
  for (const std::string& v : values) {
    points.push_back(CodePoints(v));
    width = std::max(width, points.back().size());
  }
  std::string data;
  for (const auto& p : points) {
    for (std::size_t i = 0; i < width; ++i) PutLittleEndian(data, i < p.size() ? p[i] : 0, 4);
  }
  Add(name, "<U" + std::to_string(width), {values.size()}, values.size(), std::move(data));
}

std::string NpzWriter::Bytes() const {
  // DOS time 00:00:00, date 1980-01-01: the archive's bytes depend on its arrays only.
  constexpr std::uint16_t kTime = 0, kDate = (0 << 9) | (1 << 5) | 1;
  std::string archive, directory;
  for (const auto& [name, data] : files_) {
    if (data.size() >= 0xffffffffu || archive.size() >= 0xffffffffu) {
      throw std::length_error("npz: an array or the archive exceeds 4 GiB (no ZIP64 here)");
    }
    const std::uint32_t crc = Crc32(data);
    const std::size_t offset = archive.size();
    // Local file header.
    PutLittleEndian(archive, 0x04034b50, 4);
    PutLittleEndian(archive, 20, 2);  // version needed: 2.0
    PutLittleEndian(archive, 0, 2);   // flags
    PutLittleEndian(archive, 0, 2);   // method: stored
    PutLittleEndian(archive, kTime, 2);
    PutLittleEndian(archive, kDate, 2);
    PutLittleEndian(archive, crc, 4);
    PutLittleEndian(archive, data.size(), 4);
    PutLittleEndian(archive, data.size(), 4);
    PutLittleEndian(archive, name.size(), 2);
    PutLittleEndian(archive, 0, 2);  // extra field length
    archive += name;
    archive += data;
    // Its central directory entry.
    PutLittleEndian(directory, 0x02014b50, 4);
    PutLittleEndian(directory, 20, 2);  // made by: 2.0
    PutLittleEndian(directory, 20, 2);  // needed: 2.0
    PutLittleEndian(directory, 0, 2);
    PutLittleEndian(directory, 0, 2);
    PutLittleEndian(directory, kTime, 2);
    PutLittleEndian(directory, kDate, 2);
    PutLittleEndian(directory, crc, 4);
    PutLittleEndian(directory, data.size(), 4);
    PutLittleEndian(directory, data.size(), 4);
    PutLittleEndian(directory, name.size(), 2);
    PutLittleEndian(directory, 0, 2);  // extra
    PutLittleEndian(directory, 0, 2);  // comment
    PutLittleEndian(directory, 0, 2);  // disk
    PutLittleEndian(directory, 0, 2);  // internal attributes
    PutLittleEndian(directory, 0, 4);  // external attributes
    PutLittleEndian(directory, offset, 4);
    directory += name;
  }
  const std::size_t directory_offset = archive.size();
  archive += directory;
  // End of central directory.
  PutLittleEndian(archive, 0x06054b50, 4);
  PutLittleEndian(archive, 0, 2);
  PutLittleEndian(archive, 0, 2);
  PutLittleEndian(archive, files_.size(), 2);
  PutLittleEndian(archive, files_.size(), 2);
  PutLittleEndian(archive, directory.size(), 4);
  PutLittleEndian(archive, directory_offset, 4);
  PutLittleEndian(archive, 0, 2);  // comment length
  return archive;
}

}  // namespace rlc
