// Binary encoding of plain data, shared by engine checkpoints and the runner's resume points.
//
// Values are written in the machine's own representation (a point is read back by a build for
// the same kind of machine); a vector or string is a uint64 count followed by its elements.
// Both ends work on a file or on bytes in memory. A reader never reads or allocates past the
// end of its input: a count that does not fit what is left fails the read, so a truncated or
// corrupt file gives ok() == false rather than a huge allocation.
#ifndef DEMSVC_WORKER_ENGINE_BYTE_IO_H_
#define DEMSVC_WORKER_ENGINE_BYTE_IO_H_

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace dem {

class ByteWriter {
 public:
  ByteWriter() = default;                      // into bytes()
  explicit ByteWriter(FILE* f) : file_(f) {}   // into an open file

  template <class T>
  void Put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Write(&v, sizeof v);
  }
  // n elements, no count.
  template <class T>
  void PutArray(const T* p, size_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    Write(p, n * sizeof(T));
  }
  template <class T>
  void PutVec(const std::vector<T>& v) {
    Put<uint64_t>(v.size());
    PutArray(v.data(), v.size());
  }
  void PutString(std::string_view v) {
    Put<uint64_t>(v.size());
    Write(v.data(), v.size());
  }

  bool ok() const { return ok_; }
  const std::string& bytes() const { return bytes_; }

 private:
  void Write(const void* p, size_t n) {
    if (n == 0 || !ok_) return;
    if (file_ != nullptr) {
      ok_ = std::fwrite(p, 1, n, file_) == n;
    } else {
      bytes_.append(static_cast<const char*>(p), n);
    }
  }
  FILE* file_ = nullptr;
  std::string bytes_;
  bool ok_ = true;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : bytes_(bytes), left_(bytes.size()) {}
  // From the file's current position to its end.
  explicit ByteReader(FILE* f) : file_(f) {
    const long at = std::ftell(f);
    if (at < 0 || std::fseek(f, 0, SEEK_END) != 0) {
      ok_ = false;
      return;
    }
    const long end = std::ftell(f);
    ok_ = end >= at && std::fseek(f, at, SEEK_SET) == 0;
    left_ = ok_ ? static_cast<uint64_t>(end - at) : 0;
  }

  template <class T>
  void Get(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    Read(&v, sizeof v);
  }
  // n elements, no count (PutArray's).
  template <class T>
  void GetArray(std::vector<T>& v, uint64_t n) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (!ok_ || n > left_ / sizeof(T)) {
      ok_ = false;
      return;
    }
    v.resize(n);
    Read(v.data(), n * sizeof(T));
  }
  // A vector; `expect` >= 0 requires that length.
  template <class T>
  void GetVec(std::vector<T>& v, long expect = -1) {
    uint64_t n = 0;
    Get(n);
    if (expect >= 0 && n != static_cast<uint64_t>(expect)) ok_ = false;
    GetArray(v, n);
  }
  void GetString(std::string& v) {
    uint64_t n = 0;
    Get(n);
    if (!ok_ || n > left_) {
      ok_ = false;
      return;
    }
    v.resize(n);
    Read(v.data(), n);
  }

  bool ok() const { return ok_; }
  bool at_end() const { return left_ == 0; }

 private:
  void Read(void* p, size_t n) {
    if (!ok_ || n > left_) {
      ok_ = false;
      return;
    }
    if (n == 0) return;
    if (file_ != nullptr) {
      ok_ = std::fread(p, 1, n, file_) == n;
    } else {
      std::memcpy(p, bytes_.data() + (bytes_.size() - left_), n);
    }
    left_ -= n;
  }
  FILE* file_ = nullptr;
  std::string_view bytes_;
  uint64_t left_ = 0;
  bool ok_ = true;
};

}  // namespace dem

#endif  // DEMSVC_WORKER_ENGINE_BYTE_IO_H_
