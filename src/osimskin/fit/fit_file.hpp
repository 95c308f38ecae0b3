// The fit file (`osimskin fit -o FILE`): a FittedBody in a compact binary form, written
// atomically. Layout (little-endian, as the machine writes it):
//
//   8 bytes   magic "OSKFIT01" (the format's version is its last two characters)
//   8 bytes   n, the header's length (uint64)
//   n bytes   a JSON header: template, model, bodies (names, Model::bodies order), vertices (V),
//             triangles (F), q0 (dof numbers), bind (one row-major 3x3 rotation and a
//             translation, 12 numbers, per body), report (the fit report), arrays_xxh64 (the
//             XXH64 of every byte after the header, 16 hex digits; absent in older files)
//   V x 3 doubles   rest_vertices
//   F x 3 int32     triangles
//   V x 4 int32     weight_bodies
//   V x 4 floats    weight_values
//
// and nothing after. A file is validated by its checksum and its structure (see read_fit).
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

void write_fit(const std::filesystem::path& file, const FittedBody& body, const nlohmann::json& report);

// Reads a fit file (core/input_file.hpp's checks: no folders, devices, FIFOs, files over 1 GiB)
// and validates it: the magic, the header's length and fields, the arrays' sizes against the
// bytes left (exactly), their checksum, finite numbers, triangle and body indices in range, non-negative
// weights, one bind transform per body. InputError naming the file and what was expected for
// anything else (a truncated, corrupted or foreign file).
FittedBody read_fit(const std::filesystem::path& file);

// read_fit's checks on a fit file's bytes (`file` names it in errors); for fuzzing.
FittedBody parse_fit(const std::string& bytes, const std::filesystem::path& file);

// InputError unless `body` was fitted to a model with `model`'s bodies (names, in order) and
// coordinates (count): a fit is reused only with its own model.
void check_fit_matches_model(const FittedBody& body, const osim::Model& model, const std::filesystem::path& file);

}  // namespace osimskin::fit
