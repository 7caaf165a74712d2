#pragma once
// Deterministic mutations of a valid input for fuzz-style tests (docs/reliability.md): byte
// flips, truncation, inserted 0xFF / NUL / huge numbers / deep nesting / NaN-like words,
// duplicated and deleted slices. One to three operations per mutation.
#include <cstdint>
#include <random>
#include <string>

namespace spancal::testing {

inline std::string mutate(const std::string& seed, std::mt19937_64& rng) {
  static const char* const kWords[] = {"1e999",
                                       "-1e999",
                                       "18446744073709551616",
                                       "nan",
                                       "inf",
                                       "-inf",
                                       "99999999999999999999",
                                       "-1",
                                       "1e-400",
                                       "true",
                                       "null",
                                       "\"\"",
                                       "0x7fffffff"};
  std::string s = seed;
  auto pos = [&](std::size_t n) {
    return n == 0 ? std::size_t{0} : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  };
  const int ops = std::uniform_int_distribution<int>(1, 3)(rng);
  for (int k = 0; k < ops; ++k) {
    switch (std::uniform_int_distribution<int>(0, 8)(rng)) {
      case 0:  // flip one bit
        if (!s.empty()) s[pos(s.size())] ^= static_cast<char>(1u << pos(8));
        break;
      case 1:  // truncate
        s.resize(pos(s.size() + 1));
        break;
      case 2:  // 0xFF
        s.insert(pos(s.size() + 1), 1, static_cast<char>(0xFF));
        break;
      case 3:  // NUL
        s.insert(pos(s.size() + 1), 1, '\0');
        break;
      case 4:  // a hostile number or word
        s.insert(pos(s.size() + 1), kWords[pos(sizeof kWords / sizeof kWords[0])]);
        break;
      case 5: {  // deep nesting
        const std::size_t depth = 10 + pos(5000);
        const std::size_t at = pos(s.size() + 1);
        const bool obj = pos(2) == 0;
        std::string open, close;
        for (std::size_t d = 0; d < depth; ++d) {
          open += obj ? "{\"a\":" : "[";
          close += obj ? "}" : "]";
        }
        s.insert(at, open + "1" + (pos(2) ? close : ""));
        break;
      }
      case 6: {  // duplicate a slice (keys twice, tables twice)
        const std::size_t a = pos(s.size() + 1), n = pos(200);
        const std::string slice = s.substr(a, n);
        s.insert(pos(s.size() + 1), slice);
        break;
      }
      case 7: {  // delete a slice
        const std::size_t a = pos(s.size() + 1);
        s.erase(a, pos(100));
        break;
      }
      case 8:  // a random byte
        s.insert(pos(s.size() + 1), 1, static_cast<char>(pos(256)));
        break;
    }
  }
  return s;
}

}  // namespace spancal::testing
