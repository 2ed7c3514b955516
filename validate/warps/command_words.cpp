#include <warpcheck/validate/warps/command_words.h>

#include <fmt/format.h>

#include <algorithm>
#include <iterator>

#include <warpcheck/raytrace/io/input_error.h>

namespace warpcheck {

namespace {

constexpr const char* kFlag = "--command";

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\n'; }

bool isPlaceholderName(const std::string& name) {
  return std::any_of(std::begin(kCommandPlaceholders), std::end(kCommandPlaceholders),
                     [&](const char* p) { return name == p; });
}

}  // namespace

std::vector<std::string> splitCommandLine(const std::string& command) {
  std::vector<std::string> words;
  std::string word;
  bool inWord = false;
  for (size_t i = 0; i < command.size(); ++i) {
    const char c = command[i];
    if (isBlank(c)) {
      if (inWord) words.push_back(std::move(word));
      word.clear();
      inWord = false;
      continue;
    }
    inWord = true;
    if (c == '\\') {
      if (++i == command.size()) throw InputError("", kFlag, "ends with a lone backslash");
      word += command[i];
    } else if (c == '\'') {
      const size_t close = command.find('\'', i + 1);
      if (close == std::string::npos) {
        throw InputError("", kFlag, fmt::format("unterminated ' quote at byte {}", i));
      }
      word += command.substr(i + 1, close - i - 1);
      i = close;
    } else if (c == '"') {
      const size_t open = i;
      for (++i; i < command.size() && command[i] != '"'; ++i) {
        if (command[i] == '\\' && i + 1 < command.size() &&
            (command[i + 1] == '"' || command[i + 1] == '\\'))
          ++i;
        word += command[i];
      }
      if (i == command.size()) {
        throw InputError("", kFlag, fmt::format("unterminated \" quote at byte {}", open));
      }
    } else {
      word += c;
    }
  }
  if (inWord) words.push_back(std::move(word));
  if (words.empty()) throw InputError("", kFlag, "is empty: give a program and its arguments");
  return words;
}

std::string expandPlaceholders(const std::string& word,
                               const std::map<std::string, std::string>& values) {
  std::string out;
  for (size_t i = 0; i < word.size(); ++i) {
    const char c = word[i];
    if ((c == '{' || c == '}') && i + 1 < word.size() && word[i + 1] == c) {
      out += c;  // {{ or }}
      ++i;
      continue;
    }
    if (c == '}') {
      throw InputError("", kFlag,
                       fmt::format("a lone '}}' in '{}' (write }}}} for a literal brace)", word));
    }
    if (c != '{') {
      out += c;
      continue;
    }
    const size_t close = word.find('}', i);
    const std::string name = close == std::string::npos ? "" : word.substr(i + 1, close - i - 1);
    if (close == std::string::npos || !isPlaceholderName(name)) {
      throw InputError(
          "", kFlag,
          fmt::format("unknown placeholder '{}' in '{}' (known: {{{}}}; write {{{{ for a "
                      "literal brace)",
                      close == std::string::npos ? word.substr(i) : "{" + name + "}", word,
                      fmt::join(kCommandPlaceholders, "} {")));
    }
    out += values.at(name);
    i = close;
  }
  return out;
}

}  // namespace warpcheck
