// Argument checks shared by the function implementations (function.cpp, gcv_spline.cpp). They
// throw std::invalid_argument with the words read_function turns into an InputError naming the
// element. Not part of the public API.
#pragma once

#include <cstddef>
#include <vector>

namespace osimskin::osim::function_checks {

// std::invalid_argument unless order is 1 or 2.
void check_order(int order);

// std::invalid_argument ("<what> must be a finite number") unless v is finite.
void require_finite(const char* what, double v);

// x and y of equal length, at least min_points, all finite, x strictly increasing.
void check_points(const std::vector<double>& x, const std::vector<double>& y, std::size_t min_points);

}  // namespace osimskin::osim::function_checks
