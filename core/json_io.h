// The one way a JSON input is read (docs/input_limits.md): every reader of a design, study,
// optimizer spec, measured data, experiments or results file goes through load_json_file, and
// every error message that shows a value shows excerpt(value), never value.dump().
//
// Refused, each as an InputError naming the file and where (line and column):
//  - a path that is a directory, missing or unreadable, or a file larger than kMaxJsonFileBytes;
//  - nesting of arrays and objects deeper than kMaxJsonDepth (nlohmann's dump() and copy recurse
//    once per level: 100,000 levels overflow the stack);
//  - malformed JSON, including invalid UTF-8 and lone UTF-16 surrogates in strings;
//  - numbers beyond the range of a double (about +-1.8e308).
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

namespace sprawl {

inline constexpr int kMaxJsonDepth = 64;                                  // nested arrays/objects
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t(256) << 20;  // 256 MiB
inline constexpr std::size_t kExcerptChars = 80;                          // shown of a value in a message
inline constexpr std::size_t kMaxKeyShown = 120;                          // shown of an unknown key

// Why `path` cannot be read as an input file ("no such file", "it is a directory, expected a
// file", "not readable", too large), or "" if it can.
std::string input_file_problem(const std::string& path);

// The bytes of `path`; `what` names the file in messages ("design file", "study file", ...).
std::string read_input_file(const std::string& path, const std::string& what = "file");

// `text` parsed, with the limits above; `source` (a file name or "--set") and `key` name it in
// messages.
nlohmann::json parse_json_text(const std::string& text, const std::string& source, const std::string& key = "");
nlohmann::ordered_json parse_ordered_json_text(const std::string& text, const std::string& source,
                                               const std::string& key = "");

// read_input_file + parse_json_text.
nlohmann::json load_json_file(const std::string& path, const std::string& what = "file");
nlohmann::ordered_json load_ordered_json_file(const std::string& path, const std::string& what = "file");

// The nesting depth of the JSON text, stopping at the first level beyond `limit` (so O(n), no
// recursion); `where` gets the byte offset at which the limit was passed.
int json_text_depth(const std::string& text, int limit, std::size_t* where = nullptr);

// True if `s` is valid UTF-8 (no overlong forms, no surrogates); else `bad` gets the offset.
bool valid_utf8(const std::string& s, std::size_t* bad = nullptr);

// At most `max_chars` characters of `s` (cut on a UTF-8 boundary, "..." appended when cut), with
// invalid UTF-8 bytes and control characters shown as \xNN.
std::string excerpt_text(const std::string& s, std::size_t max_chars = kExcerptChars);

// A bounded rendering of a JSON value for messages: at most about `max_chars` characters, "..."
// where cut. Its recursion stops when the budget is spent, so a value of any depth is safe.
std::string excerpt(const nlohmann::json& j, std::size_t max_chars = kExcerptChars);
std::string excerpt(const nlohmann::ordered_json& j, std::size_t max_chars = kExcerptChars);

}  // namespace sprawl
