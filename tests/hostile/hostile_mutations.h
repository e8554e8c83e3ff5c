#pragma once

// The generated part of the hostile table: every value of an example
// request replaced by every wrong type, by extreme numbers and empty
// containers, removed, or given an unknown sibling (hostile_cases.h).

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/hostile/hostile_cases.h"

namespace drc::hostile {

/// The deadline each generated case asks for: none of the examples takes
/// a second, so a mutation that runs longer is a defect, found sooner.
inline constexpr const char* kCaseDeadlineHeader = "Drc-Deadline-Ms: 5000";

/// Appends to `cases` the mutations of `example.body`, each POSTed to
/// `example.route` with kCaseDeadlineHeader. Visits every object member and
/// the first item of every array. `seen` (shared by all examples) skips a
/// mutation an earlier example of the same route already made: the same
/// value at the same pointer replaced by the same thing (an experiment's
/// controller fields count as the controllers' route: one decoder).
void AddMutationCases(const ExampleRequest& example, std::set<std::string>* seen,
                      std::vector<HostileCase>* cases);

/// The POST of `body` (JSON text, sent as is) to `route` as raw bytes, with
/// Content-Type application/json and `extra_headers`.
std::string JsonPost(const std::string& route, const std::string& body,
                     const std::vector<std::string>& extra_headers = {});

}  // namespace drc::hostile
