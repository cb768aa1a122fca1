// Little-endian byte writer and reader. The reader has a sticky error flag: a read past the end
// returns zeros and sets failed(); callers check once after a group of reads.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

namespace relume {

class ByteWriter {
public:
    void u8(uint8_t v) { buf_.push_back(v); }
    void u16(uint16_t v) { put(&v, 2); }
    void u32(uint32_t v) { put(&v, 4); }
    void u64(uint64_t v) { put(&v, 8); }
    void i16(int16_t v) { put(&v, 2); }
    void i32(int32_t v) { put(&v, 4); }
    void f32(float v) { put(&v, 4); }
    void f64(double v) { put(&v, 8); }
    void bytes(std::span<const uint8_t> b) { buf_.insert(buf_.end(), b.begin(), b.end()); }
    void str(const std::string& s) {
        u32(uint32_t(s.size()));
        put(s.data(), s.size());
    }
    // A u32 length then the bytes.
    void blob(std::span<const uint8_t> b) {
        u32(uint32_t(b.size()));
        bytes(b);
    }
    size_t size() const { return buf_.size(); }
    std::vector<uint8_t>& buffer() { return buf_; }
    std::vector<uint8_t> take() { return std::move(buf_); }

private:
    std::vector<uint8_t> buf_;
    void put(const void* p, size_t n) {
        const auto* b = static_cast<const uint8_t*>(p);
        buf_.insert(buf_.end(), b, b + n);
    }
};

class ByteReader {
public:
    ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
    explicit ByteReader(std::span<const uint8_t> s) : data_(s.data()), size_(s.size()) {}
    uint8_t u8() { return get<uint8_t>(); }
    uint16_t u16() { return get<uint16_t>(); }
    uint32_t u32() { return get<uint32_t>(); }
    uint64_t u64() { return get<uint64_t>(); }
    int16_t i16() { return get<int16_t>(); }
    int32_t i32() { return get<int32_t>(); }
    float f32() { return get<float>(); }
    double f64() { return get<double>(); }
    // A string of at most maxLen bytes (longer sets failed()).
    std::string str(size_t maxLen = 4096) {
        uint32_t n = u32();
        if (failed_ || n > maxLen || n > remaining()) {
            failed_ = true;
            return {};
        }
        std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
        pos_ += n;
        return s;
    }
    // A u32-length blob, returned as a view into the input.
    std::span<const uint8_t> blob() {
        uint32_t n = u32();
        if (failed_ || n > remaining()) {
            failed_ = true;
            return {};
        }
        std::span<const uint8_t> s(data_ + pos_, n);
        pos_ += n;
        return s;
    }
    void skip(size_t n) {
        if (failed_ || n > remaining()) {
            failed_ = true;
            return;
        }
        pos_ += n;
    }
    size_t remaining() const { return size_ - pos_; }
    size_t position() const { return pos_; }
    bool failed() const { return failed_; }
    void fail() { failed_ = true; }

private:
    const uint8_t* data_;
    size_t size_;
    size_t pos_ = 0;
    bool failed_ = false;
    template <class T> T get() {
        T v{};
        if (failed_ || remaining() < sizeof(T)) {
            failed_ = true;
            return v;
        }
        std::memcpy(&v, data_ + pos_, sizeof(T));
        pos_ += sizeof(T);
        return v;
    }
};

uint32_t crc32(const uint8_t* data, size_t size);

} // namespace relume
