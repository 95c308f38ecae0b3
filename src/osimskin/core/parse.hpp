// Locale-independent number parsing shared by every reader.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

namespace osimskin {

// Parses a whole token as a double: decimal, e-notation, a leading '+', and the spellings of
// infinity and NaN that OpenSim and motion-capture software write (inf, Inf, -Inf, NaN, nan,
// 1.#INF, 1.#QNAN, -1.#IND). Returns nullopt if the token is not entirely a number.
std::optional<double> parse_double(std::string_view token);

// Splits on spaces, tabs, CR and LF and parses every token; nullopt if any token is not a number.
std::optional<std::vector<double>> parse_doubles(std::string_view text);

// Trims ASCII whitespace (space, tab, CR, LF) from both ends.
std::string_view trim(std::string_view s);

}  // namespace osimskin
