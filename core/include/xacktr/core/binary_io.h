// Little-endian byte serialization with bounds-checked reading. Every read past the end, or of a
// value a caller rejects, is an Error naming the source (file path or "snapshot") and the offset.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "xacktr/core/error.h"

namespace xacktr {

static_assert(std::endian::native == std::endian::little, "xacktr formats assume a little-endian host");

// Appends to a caller-owned vector (reuse it to avoid allocation on hot paths).
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(&out) {}

  template <typename T>
  requires std::is_arithmetic_v<T> || std::is_enum_v<T>
  void put(T value) {
    const std::size_t at = out_->size();
    out_->resize(at + sizeof(T));
    std::memcpy(out_->data() + at, &value, sizeof(T));
  }
  void put_bytes(std::span<const std::uint8_t> bytes) { out_->insert(out_->end(), bytes.begin(), bytes.end()); }
  template <typename T>
  requires std::is_trivially_copyable_v<T>
  void put_array(std::span<const T> values) {
    const std::size_t at = out_->size();
    out_->resize(at + values.size_bytes());
    if (!values.empty()) std::memcpy(out_->data() + at, values.data(), values.size_bytes());
  }
  // Length-prefixed (u32) string.
  void put_string(std::string_view text) {
    put(static_cast<std::uint32_t>(text.size()));
    put_bytes(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
  }
  [[nodiscard]] std::size_t size() const noexcept { return out_->size(); }
  [[nodiscard]] std::vector<std::uint8_t>& buffer() noexcept { return *out_; }

 private:
  std::vector<std::uint8_t>* out_;
};

// Reads from a borrowed span; the span must outlive the reader.
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string source) : bytes_(bytes), source_(std::move(source)) {}

  template <typename T>
  requires std::is_arithmetic_v<T> || std::is_enum_v<T>
  [[nodiscard]] T get() {
    require(sizeof(T), "value");
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  // Reads an integer and rejects it unless lo <= value <= hi.
  template <typename T>
  requires std::is_integral_v<T>
  [[nodiscard]] T get_in_range(T lo, T hi, std::string_view what) {
    const std::size_t at = pos_;
    const T value = get<T>();
    if (value < lo || value > hi) {
      fail_at(at, std::string(what) + " out of range: " + std::to_string(value) + " (allowed " + std::to_string(lo) +
                      ".." + std::to_string(hi) + ")");
    }
    return value;
  }
  // Reads a floating-point value and rejects NaN and infinities.
  template <typename T>
  requires std::is_floating_point_v<T>
  [[nodiscard]] T get_finite(std::string_view what) {
    const std::size_t at = pos_;
    const T value = get<T>();
    if (!std::isfinite(value)) fail_at(at, std::string(what) + " is not finite");
    return value;
  }
  [[nodiscard]] std::span<const std::uint8_t> get_bytes(std::size_t n, std::string_view what = "bytes") {
    require(n, what);
    auto view = bytes_.subspan(pos_, n);
    pos_ += n;
    return view;
  }
  template <typename T>
  requires std::is_trivially_copyable_v<T>
  void get_array(std::span<T> out, std::string_view what = "array") {
    require(out.size_bytes(), what);
    if (!out.empty()) std::memcpy(out.data(), bytes_.data() + pos_, out.size_bytes());
    pos_ += out.size_bytes();
  }
  [[nodiscard]] std::string get_string(std::size_t max_length = 1U << 20U) {
    const auto n = get_in_range<std::uint32_t>(0, static_cast<std::uint32_t>(max_length), "string length");
    auto view = get_bytes(n, "string");
    return {reinterpret_cast<const char*>(view.data()), view.size()};
  }
  // Fails unless every byte has been consumed: trailing garbage is damage too.
  void expect_end() const {
    if (pos_ != bytes_.size()) {
      fail_at(pos_, std::to_string(bytes_.size() - pos_) + " unexpected trailing bytes");
    }
  }
  [[noreturn]] void fail(const std::string& problem) const { fail_at(pos_, problem); }
  [[nodiscard]] std::size_t position() const noexcept { return pos_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return bytes_.size() - pos_; }
  [[nodiscard]] const std::string& source() const noexcept { return source_; }

 private:
  void require(std::size_t n, std::string_view what) const {
    if (n > bytes_.size() - pos_) {
      fail_at(pos_, "truncated: need " + std::to_string(n) + " bytes for " + std::string(what) + ", " +
                        std::to_string(bytes_.size() - pos_) + " left");
    }
  }
  [[noreturn]] void fail_at(std::size_t offset, const std::string& problem) const {
    throw_bad_input(source_, "at byte " + std::to_string(offset) + ": " + problem);
  }

  std::span<const std::uint8_t> bytes_;
  std::string source_;
  std::size_t pos_ = 0;
};

}  // namespace xacktr
