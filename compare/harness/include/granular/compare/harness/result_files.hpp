#pragma once
// The point files: one JSON file per finished task in DIR/points/, with the
// settings fingerprint of its method and a checksum of its content, so that
// reruns skip finished work, stale or damaged files are recomputed and
// shards merge.
#include <string>

#include "granular/compare/harness/results.hpp"

namespace granular::compare {

/// JSON of a result, including the settings fingerprint of its method.
std::string result_to_json(const Scene& s, const MethodResult& r);
/// Parses a result file; returns false if its fingerprint differs from the
/// scene's current settings for that method (the result is stale).
/// Also false (damaged, recomputed) when the checksum does not match the
/// content or a list is short.
bool result_from_json(const Scene& s, const std::string& json, MethodResult& r);
/// The same, and false unless the file's method, point and seed are the task's.
bool result_from_json(const Scene& s, const Task& t, const std::string& json, MethodResult& r);
/// File name of a task's result inside DIR/points/.
std::string result_file_name(const Task& t);

/// JSON description of the resolved scene (every key's value).
std::string scene_to_json(const Scene& s);

}  // namespace granular::compare
