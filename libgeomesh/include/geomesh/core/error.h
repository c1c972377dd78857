#pragma once
/// \file error.h
/// The exception hierarchy of libgeomesh (STYLE.md sec. 4). The library throws; it never exits,
/// aborts or writes to stdout. Messages name the entity at fault ("surface 7, face 1234: ...").

#include <stdexcept>
#include <string>

namespace geomesh {

/// Base of every geomesh exception.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Parameters or input data that violate a documented precondition (exit code 2 or 3 in tools).
class InvalidInput : public Error {
public:
    using Error::Error;
};

/// A file that cannot be opened, read, parsed or written (exit code 3 in tools).
class IoError : public Error {
public:
    using Error::Error;
};

/// An algorithm that could not reach its goal on valid input (exit code 4 in tools).
class AlgorithmFailure : public Error {
public:
    using Error::Error;
};

/// An internal invariant does not hold: a bug in geomesh (exit code 1 in tools).
class InvariantViolation : public Error {
public:
    using Error::Error;
};

namespace detail {
[[noreturn]] void assertion_failed(const char* expr,
                                   const char* file,
                                   int line,
                                   const std::string& msg);
}  // namespace detail

}  // namespace geomesh

/// Always-on check that throws InvariantViolation; cheap checks only.
#define GM_CHECK(expr, msg)                                                        \
    do {                                                                           \
        if (!(expr)) {                                                             \
            ::geomesh::detail::assertion_failed(#expr, __FILE__, __LINE__, (msg)); \
        }                                                                          \
    } while (false)

#ifndef NDEBUG
#define GM_ASSERT(expr) GM_CHECK(expr, "")
#else
#define GM_ASSERT(expr) \
    do {                \
    } while (false)
#endif

#ifdef GEOMESH_EXPENSIVE_CHECKS
#define GM_EXPENSIVE_CHECK(expr) GM_CHECK(expr, "expensive check")
#else
#define GM_EXPENSIVE_CHECK(expr) \
    do {                         \
    } while (false)
#endif
