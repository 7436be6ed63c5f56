// Knowing the jolt message types inside a log: identification by the lcm-gen fingerprint (the
// first 8 bytes of every encoded message), so tools work whatever the channel names are, and
// flattening to named columns (numbers, and the few strings that identify a row: object, camera,
// task, process names, messages) for CSV export.
#pragma once

#include <jolt/lcmio/decode.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace jolt::logtool {

// "robot_state_t", ... or "" when the fingerprint is not a jolt_msgs type.
std::string typeName(const void* data, int32_t size);

// Decodes `data` as `type` into `value` through the hardened path every process uses
// (lcmio::decode: bounds-checked before any allocation, never throws); false if it does not
// decode.
template <class Msg>
bool decodeAs(const void* data, int32_t size, Msg& value) {
  return static_cast<bool>(lcmio::decode(data, size, value));
}

// True if `data` decodes as the jolt_msgs type named `type` (typeName()); false for unknown
// names. forEachEvent uses it to skip and count malformed messages before any tool sees them.
bool decodesAs(const std::string& type, const void* data, int32_t size);

// One flattened field: a number, or a text (is_text; CSV-quoted by export).
struct Column {
  std::string name;
  double value = 0.0;
  std::string text;
  bool is_text = false;
};
using Columns = std::vector<Column>;

// CSV cells as export writes them: a number with 17 significant digits (round-trips a double;
// NaN: an empty cell), a text quoted per RFC 4180 when it holds a comma, a quote or a line
// break (its quotes doubled).
std::string csvNumber(double value);
std::string csvText(const std::string& text);

// The fields of a message as named columns: scalars by field name, arrays as name_<i>, named
// entries (counters, tasks, processes, task targets, pose targets, objects) as
// prefix_<name>_field, contacts as contact_<i>_field, wrist F/T sensors as ft_<i>_field, the
// first impact that ended the step as impact_field. Booleans are 0/1; strings are text columns
// (names, messages, procman output). Authenticated types give their auth session, counter and time
// (not the MAC bytes); camera_image_t gives its metadata (the pixels become PNG frames: export.h).
// Every type of typeName() has a flattener (flattenableTypes()). Returns false if `data` does not
// decode as `type` or the type is unknown.
bool flatten(const std::string& type, const void* data, int32_t size, Columns& out);
std::vector<std::string> flattenableTypes();

}  // namespace jolt::logtool
