// What every fuzz target checks: a parser given arbitrary bytes either succeeds or
// throws keystone::InputError. Any other exception escapes to libFuzzer, which
// reports it as a crash, like the sanitizers' findings, timeouts and excess memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

#include "keystone/error.hpp"

namespace keystone::fuzz {

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs parse(); InputError is the expected way to refuse input.
template <typename Parse>
int parse_or_refuse(Parse&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  }
  return 0;
}

// A broken invariant of a successful parse is a finding too.
inline void check(bool invariant) {
  if (!invariant) std::abort();
}

}  // namespace keystone::fuzz
