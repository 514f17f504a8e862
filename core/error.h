// Errors that name what the user got wrong. The CLI maps InputError to exit code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace sprawl {

// Bad input: a file, key or value the user supplied. `what()` is the full message, of the form
// "<file>: key '<dotted.key>': got <value>, expected <what was expected>".
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& key, const std::string& message)
      : std::runtime_error(compose(file, key, message)), file_(file), key_(key) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  static std::string compose(const std::string& file, const std::string& key, const std::string& m) {
    std::string s;
    if (!file.empty()) s += file + ": ";
    if (!key.empty()) s += "key '" + key + "': ";
    return s + m;
  }
  std::string file_, key_;
};

}  // namespace sprawl
