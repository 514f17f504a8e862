#include "core/json_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/error.h"

namespace sprawl {
namespace {

std::string position(const std::string& text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// The one scanner of JSON text outside its string literals (escapes honoured): calls
// on_bracket(offset, +1) at every '[' or '{' and (offset, -1) at every ']' or '}', and stops when
// it returns false. Used for the nesting-depth limit and for an excerpt's unclosed brackets.
template <class F>
void scan_brackets(const std::string& text, F on_bracket) {
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (!on_bracket(i, +1)) return;
    } else if (c == ']' || c == '}') {
      if (!on_bracket(i, -1)) return;
    }
  }
}

// nlohmann's message, bounded (its "last read: '...'" can echo a whole long token) and made
// printable.
std::string bounded_what(const std::exception& e) { return excerpt_text(e.what(), 240); }

template <class J>
J parse_checked(const std::string& text, const std::string& source, const std::string& key) {
  std::size_t where = 0;
  if (json_text_depth(text, kMaxJsonDepth, &where) > kMaxJsonDepth)
    throw InputError(source, key,
                     "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels at " +
                         position(text, where) + " (the limit of docs/input_limits.md)");
  try {
    return J::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Both phrases: the design/measured readers said "malformed JSON", the spec readers "not valid JSON".
    throw InputError(source, key, "not valid JSON (malformed JSON): " + bounded_what(e));
  } catch (const nlohmann::json::out_of_range& e) {
    // 406: "number overflow parsing '1e309'"
    throw InputError(
        source, key,
        "a number beyond the range of a double (|x| <= 1.8e308, docs/input_limits.md): " + bounded_what(e));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source, key, "unreadable JSON: " + bounded_what(e));
  }
}

template <class J>
void excerpt_into(const J& j, std::string& out, std::size_t limit) {
  if (out.size() >= limit) return;
  if (j.is_object()) {
    out += '{';
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (out.size() >= limit) return;
      if (!first) out += ',';
      first = false;
      out += '"' + excerpt_text(it.key(), limit - std::min(limit, out.size())) + "\":";
      excerpt_into(it.value(), out, limit);
    }
    if (out.size() < limit) out += '}';
  } else if (j.is_array()) {
    out += '[';
    bool first = true;
    for (const auto& v : j) {
      if (out.size() >= limit) return;
      if (!first) out += ',';
      first = false;
      excerpt_into(v, out, limit);
    }
    if (out.size() < limit) out += ']';
  } else if (j.is_string()) {
    out += '"' + excerpt_text(j.template get_ref<const std::string&>(), limit - std::min(limit, out.size())) + '"';
  } else if (j.is_number_float() && !std::isfinite(j.template get<double>())) {
    const double d = j.template get<double>();
    out += std::isnan(d) ? "nan" : d > 0 ? "inf" : "-inf";  // dump() would say null
  } else {
    out += j.dump();  // a scalar: a few characters
  }
}

template <class J>
std::string excerpt_of(const J& j, std::size_t max_chars) {
  std::string out;
  excerpt_into(j, out, max_chars);
  if (out.size() > max_chars) {
    std::size_t cut = max_chars;
    while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0) == 0x80) --cut;  // a UTF-8 boundary
    out = out.substr(0, cut) + "...";
  } else {
    // A cut inside excerpt_into leaves brackets open: say so.
    int open = 0;
    scan_brackets(out, [&](std::size_t, int step) {
      open += step;
      return true;
    });
    if (open > 0 && (out.size() < 3 || out.compare(out.size() - 3, 3, "...") != 0)) out += "...";
  }
  return out;
}

}  // namespace

std::string input_file_problem(const std::string& path) {
  if (path.empty()) return "an empty path, expected a file name";
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return "no such file";
  if (std::filesystem::is_directory(status)) return "it is a directory, expected a file";
  if (!std::ifstream(path, std::ios::binary)) return "not readable";
  if (std::filesystem::is_regular_file(status)) {
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec && size > kMaxJsonFileBytes)
      return std::to_string(size) + " bytes, expected at most " + std::to_string(kMaxJsonFileBytes) +
             " (docs/input_limits.md)";
  }
  return "";
}

std::string read_input_file(const std::string& path, const std::string& what) {
  if (path.empty()) throw InputError("", what, "got an empty path, expected a file name");
  if (const std::string why = input_file_problem(path); !why.empty())
    throw InputError(
        path, "",
        (why == "no such file" || why == "not readable" ? "cannot open the " : "cannot read the ") + what + ": " + why);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot read the " + what + ": not readable");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw InputError(path, "", "cannot read the " + what);
  std::string s = bytes.str();
  if (s.size() > kMaxJsonFileBytes)
    throw InputError(
        path, "",
        "the " + what + " has more than " + std::to_string(kMaxJsonFileBytes) + " bytes (docs/input_limits.md)");
  return s;
}

nlohmann::json parse_json_text(const std::string& text, const std::string& source, const std::string& key) {
  return parse_checked<nlohmann::json>(text, source, key);
}

nlohmann::ordered_json parse_ordered_json_text(const std::string& text, const std::string& source,
                                               const std::string& key) {
  return parse_checked<nlohmann::ordered_json>(text, source, key);
}

nlohmann::json load_json_file(const std::string& path, const std::string& what) {
  return parse_json_text(read_input_file(path, what), path);
}

nlohmann::ordered_json load_ordered_json_file(const std::string& path, const std::string& what) {
  return parse_ordered_json_text(read_input_file(path, what), path);
}

int json_text_depth(const std::string& text, int limit, std::size_t* where) {
  int depth = 0, deepest = 0;
  scan_brackets(text, [&](std::size_t i, int step) {
    depth += step;
    deepest = std::max(deepest, depth);
    if (depth <= limit) return true;
    if (where) *where = i;
    return false;
  });
  return deepest;
}

bool valid_utf8(const std::string& s, std::size_t* bad) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    std::size_t len = 0;
    unsigned cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4;
      cp = c & 0x07;
    } else {
      if (bad) *bad = i;
      return false;
    }
    if (i + len > n) {
      if (bad) *bad = i;
      return false;
    }
    for (std::size_t k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) {
        if (bad) *bad = i;
        return false;
      }
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    const bool overlong = (len == 2 && cp < 0x80) || (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000);
    if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) {
      if (bad) *bad = i;
      return false;
    }
    i += len;
  }
  return true;
}

std::string excerpt_text(const std::string& s, std::size_t max_chars) {
  std::string out;
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n && out.size() < max_chars) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    std::size_t len = 1;
    if (c >= 0x80) {
      std::size_t bad = 0;
      len = (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 : (c & 0xF8) == 0xF0 ? 4 : 1;
      if (len == 1 || i + len > n || !valid_utf8(s.substr(i, len), &bad)) {
        static const char* hex = "0123456789abcdef";
        out += "\\x";
        out += hex[c >> 4];
        out += hex[c & 15];
        ++i;
        continue;
      }
      out.append(s, i, len);
    } else if (c < 0x20 || c == 0x7F) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
    i += len;
  }
  if (i < n) out += "...";
  return out;
}

std::string excerpt(const nlohmann::json& j, std::size_t max_chars) { return excerpt_of(j, max_chars); }
std::string excerpt(const nlohmann::ordered_json& j, std::size_t max_chars) { return excerpt_of(j, max_chars); }

}  // namespace sprawl
