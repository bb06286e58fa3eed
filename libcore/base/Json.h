#pragma once
/// @file Json.h
/// @brief JSON files (comments allowed on read) with errors that name the file.

#include <filesystem>

#include <nlohmann/json.hpp>

namespace simulcap {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;

/// @brief Parses a JSON file; // and /* */ comments are allowed. Throws InputError with
/// the file, line and column on a syntax error.
OrderedJson readJsonFile(const std::filesystem::path& path);

/// @brief Atomically writes @p json (2-space indent, trailing newline).
void writeJsonAtomic(const std::filesystem::path& path, const OrderedJson& json);

/// @brief Reads key @p key of @p obj as T or throws InputError naming @p file and the key.
template <class T>
T jsonField(const OrderedJson& obj, const char* key, const std::filesystem::path& file);

/// @brief The optional "first_frame" of an artifact that covers part of a sequence (pose
/// and joint files): 0 when absent; an integer >= 0, else InputError naming @p file.
int jsonFirstFrame(const OrderedJson& obj, const std::filesystem::path& file);

/// @brief Name of a JSON value's type for error messages ("number", "string", ...).
const char* jsonTypeName(const OrderedJson& value);

}  // namespace simulcap
