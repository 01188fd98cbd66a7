#pragma once
// numpy's .npz files without numpy: a ZIP archive (stored, not compressed) of .npy arrays (format
// version 1.0: magic, a header dict with descr, fortran_order and shape, then the data in C
// order). numpy.load reads them without allow_pickle: numbers, booleans and fixed-width unicode.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rlc {

class NpzWriter {
 public:
  // `values` in C order; their count must be the shape's product (an empty shape: a scalar).
  void AddDoubles(const std::string& name, const std::vector<std::size_t>& shape, const std::vector<double>& values);
  void AddIntegers(const std::string& name, const std::vector<std::size_t>& shape,
                   const std::vector<std::int64_t>& values);
  void AddBools(const std::string& name, const std::vector<std::size_t>& shape, const std::vector<bool>& values);
  // A 1-D array of strings (numpy '<U' of the longest one's length; UTF-8 in, UTF-32 stored).
  void AddStrings(const std::string& name, const std::vector<std::string>& values);

  // The archive: NAME.npy for every array, in the order added.
  std::string Bytes() const;

 private:
  void Add(const std::string& name, const std::string& descr, const std::vector<std::size_t>& shape,
           std::size_t count, std::string data);

  std::vector<std::pair<std::string, std::string>> files_;  // name.npy, its bytes
};

// The CRC-32 of ZIP (and PNG, gzip): polynomial 0xEDB88320, reflected.
std::uint32_t Crc32(const std::string& bytes);

}  // namespace rlc
