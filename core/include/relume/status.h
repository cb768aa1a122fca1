// Status values returned across the core API. No exception crosses a module boundary.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace relume {

enum class ErrorCode {
    Ok = 0,
    InvalidArgument, // a bad option or parameter
    BadInput,        // an input file that is missing, unreadable or inconsistent
    IoError,         // the operating system refused a read or write
    FormatError,     // a bundle that is corrupt, truncated or of an unknown version
    Cancelled,       // the progress callback asked to stop
    Unsupported,
    Internal,
};

class [[nodiscard]] Status {
public:
    Status() = default;
    static Status ok() { return {}; }
    static Status error(ErrorCode code, std::string message) {
        Status s;
        s.code_ = code;
        s.message_ = std::move(message);
        return s;
    }
    bool isOk() const { return code_ == ErrorCode::Ok; }
    explicit operator bool() const { return isOk(); }
    ErrorCode code() const { return code_; }
    const std::string& message() const { return message_; }

private:
    ErrorCode code_ = ErrorCode::Ok;
    std::string message_;
};

// A value or the Status that explains why there is none.
template <class T> class [[nodiscard]] Result {
public:
    Result(T value) : value_(std::move(value)) {}
    Result(Status status) : status_(std::move(status)) {}
    bool isOk() const { return value_.has_value(); }
    explicit operator bool() const { return isOk(); }
    const Status& status() const { return status_; }
    T& value() & { return *value_; }
    const T& value() const& { return *value_; }
    T&& value() && { return std::move(*value_); }
    T* operator->() { return &*value_; }
    const T* operator->() const { return &*value_; }
    T& operator*() { return *value_; }
    const T& operator*() const { return *value_; }

private:
    std::optional<T> value_;
    Status status_;
};

#define RELUME_TRY(expr)                                                                           \
    do {                                                                                           \
        ::relume::Status relume_try_status_ = (expr);                                              \
        if (!relume_try_status_.isOk())                                                            \
            return relume_try_status_;                                                             \
    } while (0)

} // namespace relume
