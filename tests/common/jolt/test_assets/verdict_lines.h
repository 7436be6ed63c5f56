// Reading a scenario report's verdict lines, for the tests that judge launched runs.
// A check prints as "  PASS  <check padded to 30> <measured>[  [expected <limit>]]"
// (logtool::printVerdicts, procs/logtool/src/verdicts.cc).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

namespace jolt::test_assets {

// The start of a check's report line up to its measured value, e.g. verdictLine("FAIL",
// "vision position error") == "  FAIL  vision position error          ".
inline std::string verdictLine(const std::string& outcome, const std::string& check) {
  char text[64];
  std::snprintf(text, sizeof(text), "  %-4s  %-30s ", outcome.c_str(), check.c_str());
  return text;
}

// The number that starts the measured value of `check` judged `outcome` in `report`; a gtest
// failure (and NaN) when the line is absent or its measured value does not start with a number.
inline double measuredValue(const std::string& report, const std::string& outcome,
                            const std::string& check) {
  const std::string line = verdictLine(outcome, check);
  const size_t at = report.find(line);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no line '" << line << "' in the report:\n" << report;
    return std::nan("");
  }
  double measured = 0.0;
  if (std::sscanf(report.c_str() + at + line.size(), "%lf", &measured) != 1) {
    ADD_FAILURE() << "no number after '" << line << "': " << report.substr(at, 120);
    return std::nan("");
  }
  return measured;
}

}  // namespace jolt::test_assets
